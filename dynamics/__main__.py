from .cli import command

if __name__ == "__main__":  # not when a spawned worker process imports it (dynamics.app.runner)
    command()
