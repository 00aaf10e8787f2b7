"""The candidate ids the station published, so that a restart gives each region its id back.

Not facts: the station rewrites them as its candidates come, move and go. Every id it ever
published stays (marked unlisted once its candidate is gone or judged), so that no later
candidate is given it again.
"""

from __future__ import annotations

from collections.abc import Mapping

from earshot.store import validate
from earshot.store.database import Database, now_text
from earshot.store.records import PublishedCandidate


class PublishedCandidates(Database):
    """The ids of a session's unjudged candidates as last published, with their positions."""

    def publish_candidates(
        self, session_id: int, listed: Mapping[int, tuple[float, float]]
    ) -> None:
        """Record the candidates the station lists now: victim id → (x_m, y_m), map frame.

        Every other id published before is kept, marked unlisted; one transaction.
        """
        rows = [
            (
                session_id,
                validate.integer("victim_id", victim_id, 1),
                validate.finite("x_m", x_m),
                validate.finite("y_m", y_m),
            )
            for victim_id, (x_m, y_m) in listed.items()
        ]
        published_at = now_text()
        with self._writing() as db:
            self._require_session(session_id)
            db.execute(
                "UPDATE candidate_ids SET listed = 0 WHERE session_id = ? AND listed = 1",
                (session_id,),
            )
            db.executemany(
                "INSERT INTO candidate_ids (session_id, victim_id, x_m, y_m, listed, "
                "published_at) VALUES (?, ?, ?, ?, 1, ?) ON CONFLICT (session_id, victim_id) "
                "DO UPDATE SET x_m = excluded.x_m, y_m = excluded.y_m, listed = 1, "
                "published_at = excluded.published_at",
                [(*row, published_at) for row in rows],
            )

    def published_candidates(self, session_id: int) -> list[PublishedCandidate]:
        """Every candidate id the session ever published, by id, with its last position."""
        with self._lock:
            self._require_session(session_id)
            rows = self._db.execute(
                "SELECT victim_id, x_m, y_m, listed FROM candidate_ids WHERE session_id = ? "
                "ORDER BY victim_id",
                (session_id,),
            ).fetchall()
        return [
            PublishedCandidate(victim_id, x_m, y_m, bool(listed))
            for victim_id, x_m, y_m, listed in rows
        ]
