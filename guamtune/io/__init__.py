"""Reading and writing the project's files: NASA's GUAM database, configuration YAML, results."""
