"""Command-line entry points: ``train.py``, ``play.py`` and the config flags they share."""
