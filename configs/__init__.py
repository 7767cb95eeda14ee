"""The shipped scenario, bounds and controller files: installed as package data ``guamtune.configs``."""
