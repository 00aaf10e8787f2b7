/** A victim's status as a word with its colour, and whether a decision is still on its way. */
import type { ShownVictim } from '../lib/store';

export function StatusWord({ status, unsent }: { status: ShownVictim['status']; unsent: boolean }) {
  return (
    <span className={`status status-${status}`}>
      {status}
      {unsent && <span className="unsent"> (not yet sent)</span>}
    </span>
  );
}
