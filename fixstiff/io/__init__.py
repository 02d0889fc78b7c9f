"""Fixture files in and results out: YAML parsing, the JSON Schema, the JSON serializer."""
