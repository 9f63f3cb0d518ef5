"""``fosusp topics``: the bench graph's topics, their message types and the QoS to read them with."""

from __future__ import annotations

import argparse
import dataclasses
import json
from typing import Any


def register(sub: Any) -> None:
    p = sub.add_parser(
        "topics",
        help="list the bench graph's topics: message type, QoS, publishers, rate, contents (units)",
        description="List every topic of the bench graph with its message type, the QoS its writers "
        "offer and a reader must request (a reliable reader of the sensor streams with a shallower "
        "queue falls behind a 1 kHz run; one that asks for transient local on a volatile topic does "
        "not match), the nodes that publish it, how often and what it carries, in SI units. What a "
        "client that reads the live streams (a live view, a drive iteration) subscribes to. The same "
        "table is in docs/SESSION.md. Starts nothing.",
    )
    p.add_argument("--json", action="store_true", help="print the table as JSON (a list of topics)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from fosusp_core.contract_topics import TOPICS, topics_table

    if args.json:
        print(json.dumps([dataclasses.asdict(t) for t in TOPICS], indent=2))
    else:
        print(topics_table())
    return 0
