"""Readers: one module per storage format, all producing a RawLog."""
