"""The control station: sessions, robot ingest, the live map's stream, victims and exports.

`earshot serve` runs it (`serve.serve`); `app.create_app` builds the FastAPI application,
`station.Station` holds the store and one `live.LiveSession` per session.
"""
