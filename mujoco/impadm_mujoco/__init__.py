__all__ = ["models", "cosim"]
