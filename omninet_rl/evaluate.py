"""``python -m omninet_rl.evaluate``: the evaluation's command line (:mod:`omninet_rl.evaluation.evaluate`)."""

from omninet_rl.evaluation.evaluate import main

if __name__ == "__main__":
    raise SystemExit(main())
