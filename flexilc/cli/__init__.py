"""The command line: Typer commands at the edge, real Hydra for composed runs."""
