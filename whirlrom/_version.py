"""The package version, in a module of its own so that low layers (the file headers) can
read it without importing the package namespace."""

__version__ = "0.1.0"
