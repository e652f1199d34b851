"""Reads a tidebench MCAP recording with the `mcap` package (pip install mcap) and prints what
it holds: channels, messages, attachments. Used by bench-rig/tests/it/mcap_recording.rs as a reader
nobody on this project wrote."""
import sys

from mcap.reader import make_reader

with open(sys.argv[1], "rb") as f:
    reader = make_reader(f)
    summary = reader.get_summary()
    channels = summary.channels
    units = {v for c in channels.values() for k, v in c.metadata.items() if k.startswith("unit.")}
    messages = sum(1 for _ in reader.iter_messages())
    attachments = sorted(a.name for a in reader.iter_attachments())
print(f"channels {len(channels)}")
print(f"messages {messages}")
print(f"units {','.join(sorted(u for u in units if u))}")
print(f"attachments {','.join(attachments)}")
