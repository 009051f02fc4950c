"""Own work: the node labels of the work each pass made, and the pass's own tracks (docs/multipass.md).
"""

from __future__ import annotations

import math

import numpy as np

from dynamics.paths import wheel_poses


class OwnWork:
    """Which work made each trench and pile node, and the pass's own tracks its wheels may run over.

    Every working pass works one *work* (a hashable key: ``"cable"``, ``"ramp"``, or its line);
    passes of one work may drive over each other's trenches and piles (docs/multipass.md, Own work).
    """

    def work_id(self, work) -> int:
        """The label (>= 1) of ``work`` (any hashable key naming what a pass works) in :attr:`made_by`."""
        if work not in self.works:
            self.works.append(work)
        return self.works.index(work) + 1

    def own_nodes(self, poses: np.ndarray, before: np.ndarray | None = None, work=None) -> np.ndarray:
        """The pass's own tracks: the node mask (nx, ny) its stations and leads may run over (docs/multipass.md).

        The nodes the transit checker's trench and pile lookups see from the rover's wheels
        over the pass's centre ``poses`` (N, 3) (:meth:`planner.routes.KeepOut.seen_nodes`:
        what the pass itself drives over) but those that another work's passes made (with
        ``work``, the key of this pass's work: :meth:`work_id`); and, with ``before`` (the
        trench-or-pile node mask before the pass), the nodes the pass itself turned into
        trench or pile.
        """
        ko, rover = self.keepout(), self.task.rover
        own = np.zeros(ko.height_map.z.shape, dtype=bool)
        for xy in wheel_poses(rover, poses).values():
            own |= ko.seen_nodes(rover.wheel, np.column_stack([xy, poses[:, 2]]))
        if work is not None:
            mine = self.made_by == self.work_id(work)
            own &= (self.made_by == 0) | mine
            # straight on beyond the first and last stations (as far as a lead may go): the trench and spoil
            # this work made there, where the pass's line goes on into its own work (a stretch of a cable
            # route whose neighbouring stretch was dug first)
            n = self.task.routes.max_lead
            for pose, sign in ((poses[0], -1.0), (poses[-1], 1.0)):
                ends = np.array([pose, [pose[0] + sign * n * math.cos(pose[2]), pose[1] + sign * n * math.sin(pose[2]),
                                        pose[2]]])
                for xy in wheel_poses(rover, ends).values():
                    own |= ko.seen_nodes(rover.wheel, np.column_stack([xy, ends[:, 2]])) & mine
        if before is not None:
            trench, pile = ko.node_masks()
            own |= (trench | pile) & ~before
        return own

    def mark_work(self, before: np.ndarray, work) -> None:
        """After a pass of ``work``: label the nodes it turned into trench or pile (``before``: the mask before it).

        Nodes that are no longer trench or pile lose their label; the others keep theirs.
        """
        trench, pile = self.keepout().node_masks()
        now = trench | pile
        self.made_by[~now] = 0
        self.made_by[now & ~before] = self.work_id(work)


__all__ = ["OwnWork"]
