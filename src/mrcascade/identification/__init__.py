"""Hammerstein model identification: static BP network, linear dynamic block, inverse network."""
