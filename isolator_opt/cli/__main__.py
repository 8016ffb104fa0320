"""``python -m isolator_opt.cli``: the same as the ``isolator-opt`` command."""

import signal
import sys

from . import main

code = main()
# the result is decided and its files written: a Ctrl-C from here on would only kill the interpreter's
# exit and turn the code into -2 (measured once in CI: reproduce wrote everything, then died of SIGINT)
signal.signal(signal.SIGINT, signal.SIG_IGN)
sys.exit(code)
