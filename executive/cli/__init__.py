"""The bt-exec command line."""
