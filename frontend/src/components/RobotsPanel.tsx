/** The session's robots: online state, last seen, batches and gaps in their data. */
import { useEffect, useState } from 'react';
import type { RobotOut } from '../lib/api';

/** A robot not heard from for this long is shown offline, s. */
export const ROBOT_OFFLINE_S = 10;

export function RobotsPanel({ robots }: { robots: RobotOut[] }) {
  const [now, setNow] = useState(Date.now());
  useEffect(() => {
    const timer = setInterval(() => setNow(Date.now()), 1000);
    return () => clearInterval(timer);
  }, []);
  return (
    <section className="panel robots" aria-labelledby="robots-title">
      <h2 id="robots-title">Robots</h2>
      {robots.length === 0 ? (
        <p className="empty">No robot yet.</p>
      ) : (
        <ul className="robot-list">
          {robots.map((robot) => {
            const seen = robot.last_seen_at ? (now - Date.parse(robot.last_seen_at)) / 1000 : null;
            const online = seen !== null && seen < ROBOT_OFFLINE_S;
            return (
              <li key={robot.robot} className="robot-row">
                <span className={`dot ${online ? 'online' : 'offline'}`} aria-hidden="true" />
                <strong>{robot.robot}</strong> <span>{online ? 'online' : 'offline'}</span>
                <span className="robot-detail">
                  last seen {seen === null ? 'never' : `${Math.max(0, Math.round(seen))} s ago`} · {robot.batches}{' '}
                  batches
                  {robot.missing_batches > 0 && <strong className="gap"> · {robot.missing_batches} missing</strong>}
                  {robot.waiting_batches > 0 && ` · ${robot.waiting_batches} waiting for poses`}
                </span>
              </li>
            );
          })}
        </ul>
      )}
    </section>
  );
}
