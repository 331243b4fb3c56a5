"""Reference solutions of the verification tests, each from the literature it cites."""
