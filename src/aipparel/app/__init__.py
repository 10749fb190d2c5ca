"""The web app: ``aipparel serve`` (FastAPI), its page and JSON API."""
