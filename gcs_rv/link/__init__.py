"""Asyncio MAVLink transport: endpoints, per-peer codec, vehicle registry, commands."""
