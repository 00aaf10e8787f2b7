/** The victims and candidates, most confident first, with their status as a word. */
import { useEffect, useRef } from 'react';
import type { ShownVictim } from '../lib/store';
import { StatusWord } from './StatusWord';

interface Props {
  victims: ShownVictim[];
  selected: number | null;
  onSelect: (victimId: number | null) => void;
  onJudge: (victimId: number, verdict: 'confirm' | 'reject') => void;
  onOpenSheet: (victimId: number) => void;
  onUndo: () => void;
  canUndo: boolean;
}

/** The two verdicts, each with its button's word and the status it gives. */
export const VERDICTS = [
  { verdict: 'confirm', label: 'Confirm', status: 'confirmed' },
  { verdict: 'reject', label: 'Reject', status: 'rejected' },
] as const;

export function formatTime(t_s: number | null): string {
  if (t_s === null) return '—';
  const minutes = Math.floor(t_s / 60);
  const seconds = t_s - minutes * 60;
  return `${minutes}:${seconds.toFixed(0).padStart(2, '0')}`;
}

export function VictimList({ victims, selected, onSelect, onJudge, onOpenSheet, onUndo, canUndo }: Props) {
  const list = useRef<HTMLOListElement | null>(null);
  useEffect(() => {
    list.current?.querySelector(`[data-victim-id="${selected}"]`)?.scrollIntoView({ block: 'nearest' });
  }, [selected]);
  return (
    <section className="panel victims" aria-labelledby="victims-title">
      <header className="panel-head">
        <h2 id="victims-title">Victims</h2>
        <span className="count">{victims.length}</span>
        <button type="button" onClick={onUndo} disabled={!canUndo} title="Undo the last confirm or reject (U)">
          Undo
        </button>
      </header>
      {victims.length === 0 ? (
        <p className="empty">Nothing heard yet.</p>
      ) : (
        <ol className="victim-list" aria-label="Victims by confidence" ref={list}>
          {victims.map((victim) => (
            <li
              key={victim.id}
              className={`victim-row${victim.id === selected ? ' selected' : ''}`}
              aria-current={victim.id === selected ? 'true' : undefined}
              data-victim-id={victim.id}
            >
              <button
                type="button"
                className="victim-select"
                aria-label={`Select victim ${victim.provisional ? '(new)' : victim.id}`}
                onClick={() => onSelect(victim.id === selected ? null : victim.id)}
              >
                <span className={`victim-number marker-${victim.status}`}>{victim.provisional ? '+' : victim.id}</span>
                <span className="victim-main">
                  <StatusWord status={victim.status} unsent={victim.unsent} />
                  <span className="victim-confidence">{Math.round(victim.confidence * 100)} %</span>
                </span>
                <span className="victim-detail">
                  ({victim.x_m.toFixed(2)}, {victim.y_m.toFixed(2)}) m · {victim.robots.join(', ') || 'by hand'} · last{' '}
                  {formatTime(victim.last_heard_s)}
                </span>
              </button>
              <span className="victim-actions">
                {VERDICTS.map(({ verdict, label, status }) => (
                  <button
                    key={verdict}
                    type="button"
                    aria-label={`${label} victim ${victim.id}`}
                    onClick={() => onJudge(victim.id, verdict)}
                    disabled={victim.provisional || victim.status === status}
                  >
                    {label}
                  </button>
                ))}
                <button
                  type="button"
                  aria-label={`Victim sheet of victim ${victim.id}`}
                  onClick={() => onOpenSheet(victim.id)}
                  disabled={victim.provisional}
                >
                  Sheet
                </button>
              </span>
            </li>
          ))}
        </ol>
      )}
      <p className="keys">Keys: ↑/↓ select · C confirm · R reject · U undo · S sheet · Esc close</p>
    </section>
  );
}
