"""Which keep-out zones a route can come near: the others may be left out of planning.

A national no-fly file holds hundreds of zones; the visibility graph (planner.model.airspace) is built on the
corners of all of them, pairwise, so 300 airports' zones 150 km round a 3 km field took 1.2 GB and minutes to
plan a field none of them touched. Leaving out the zones no route can reach changes nothing:

Every flown point is a seed (home, a pad, a hover point within r of its sensors) or lies on a shortest clear
path between two such points, and a shortest path bends only at corners of the grown zones or of the fence
(Lozano-Perez and Wesley, 1979), so it lies in the convex hull of the seeds, the fence and the grown zones it
bends round. Growing that hull by every zone whose buffer touches it, until no zone is added, gives a region
that no left-out zone's buffer reaches: every path, and every check of one, is what it was with all the zones.
"""

from __future__ import annotations

import shapely

from planner.model.airspace import DEFAULT_MARGIN_M, grown

__all__ = ["relevant_zones"]


def relevant_zones(zones, fence, seeds, buffer_m: float, margin_m: float = DEFAULT_MARGIN_M) -> tuple[int, ...]:
    """Indices (ascending) of the ``zones`` (planner.model.airspace.Zone) whose grown buffer the routes from
    ``seeds`` (a shapely geometry holding every point a route starts, ends or stops at) can reach; ``fence``:
    the operating area's polygon or None (see the module docstring)."""
    d = buffer_m + margin_m
    grown_all = [grown(z.shape, d) for z in zones]
    region = seeds if fence is None else shapely.union_all([seeds, fence])
    keep: tuple[int, ...] = ()
    while True:
        hull = region.convex_hull
        now = tuple(i for i, g in enumerate(grown_all) if g.intersects(hull))
        if now == keep:
            return keep
        keep = now
        region = shapely.union_all([hull] + [grown_all[i] for i in keep])
