"""The problem files shipped with isolator_opt, installed as the package data ``isolator_opt.problems``.

Found by name: ``isolator-opt simulate paper``; listed by ``isolator-opt problems``
(see :mod:`isolator_opt.config.shipped`).
"""
