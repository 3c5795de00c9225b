"""The launcher behind ``make up``: starts the services of deploy/services.yaml, stops them all."""
