"""The software version, recorded in every log's /uuvlab/config and every score."""

__version__ = "0.1.0"
