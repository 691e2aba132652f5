"""What crosses a boundary: the log contract and every artefact's layout, each versioned."""
