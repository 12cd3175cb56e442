"""Looking at runs: the rerun recording and its viewer layout (``recording``, ``layout``), matplotlib figures of a
trial (``plots``), offscreen videos (``video``)."""
