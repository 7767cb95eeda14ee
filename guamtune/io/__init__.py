"""The project's files: NASA's GUAM database (reading, importing, GUAM's conventions), configuration YAML."""
