"""Reads an MCAP log with the official Python `mcap` package (an independent reader) and
prints, as JSON, per topic: schema name, schema encoding, message encoding, message count,
and whether every message parsed as JSON."""
import json
import sys

from mcap.reader import make_reader

topics = {}
with open(sys.argv[1], "rb") as f:
    reader = make_reader(f)
    for schema, channel, message in reader.iter_messages():
        t = topics.setdefault(
            channel.topic,
            {
                "schema": schema.name if schema else "",
                "schema_encoding": schema.encoding if schema else "",
                "message_encoding": channel.message_encoding,
                "count": 0,
                "json": True,
            },
        )
        t["count"] += 1
        try:
            json.loads(message.data)
        except ValueError:
            t["json"] = False
    summary = reader.get_summary()
    stats = summary.statistics.message_count if summary and summary.statistics else None
print(json.dumps({"topics": topics, "statistics_message_count": stats}))
