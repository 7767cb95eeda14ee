"""The guamtune command line: parses, calls the library, prints. Nothing here computes."""
