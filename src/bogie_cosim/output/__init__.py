"""Output shared by every layer: files written atomically, figures, JSON, progress bars."""
