"""The ingestion pipeline: one pass over a raw log (``uuvlab.logs.readers``) into a MissionLog's tables.

``build.build_mission`` drives it: ``intake`` + ``vector`` decode each connection's payloads in
batches (numpy structured dtypes, a counted fallback per batch) through ``decode``'s
deserializers, ``handlers`` turn each signal kind into its table, ``checks`` records the issues
found on the way (gaps, counts, stamps), and ``timebase`` puts every topic on the log's one
time axis. ``uuvlab.logs.open`` calls it; nothing here opens files or caches.
"""
