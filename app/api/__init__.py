"""The REST API, a router per domain, mounted under /api/v1 by `app.main`."""
