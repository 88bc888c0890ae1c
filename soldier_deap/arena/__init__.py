"""The arena: map files (:mod:`.maps`) and their look-up tables (:mod:`.tables`)."""

from .maps import DEFAULT_MAP, Map, MapError, load_map, parse_map, shipped_maps
from .tables import (
    CACHE_ENV,
    TABLE_VERSION,
    Arena,
    build_tables,
    cache_folder,
    cache_path,
    clear_memory_cache,
    get_arena,
)

__all__ = [
    "CACHE_ENV",
    "DEFAULT_MAP",
    "TABLE_VERSION",
    "Arena",
    "Map",
    "MapError",
    "build_tables",
    "cache_folder",
    "cache_path",
    "clear_memory_cache",
    "get_arena",
    "load_map",
    "parse_map",
    "shipped_maps",
]
