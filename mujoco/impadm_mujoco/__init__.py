__all__ = ["models", "cosim", "panda"]
