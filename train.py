"""Train an OmniNet jump (or trot) policy: ``python train.py --help`` (installed as ``omninet-train``).

The command line lives in :mod:`omninet_rl.cli.train`; this file keeps ``python train.py`` working from a checkout.
"""

import os

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")  # before torch is imported (omninet_rl.cli.train says why)

from omninet_rl.cli.train import *  # noqa: F403  (the CLI's names, for scripts and tests that import train)
from omninet_rl.cli.train import main
from omninet_rl.cli.train_args import *  # noqa: F403

if __name__ == "__main__":
    main()
