"""The stage graph: which stage runs on what. Wiring only -- no computation lives here."""
