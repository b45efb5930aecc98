"""One module per task, plus base.py (the shared lifecycle)."""
