"""Watch and measure an OmniNet policy in MuJoCo: ``python play.py --help`` (installed as ``omninet-play``).

The command line lives in :mod:`omninet_rl.cli.play`; this file keeps ``python play.py`` working from a checkout.
"""

from omninet_rl.cli.play import *  # noqa: F403  (the CLI's names, for scripts and tests that import play)
from omninet_rl.cli.play import main

if __name__ == "__main__":
    raise SystemExit(main())
