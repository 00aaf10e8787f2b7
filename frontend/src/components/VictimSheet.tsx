/** One victim's sheet: notes and signs of life, saved as decisions. */
import { useEffect, useState } from 'react';
import type { SignsOfLife } from '../lib/api';
import type { ShownVictim } from '../lib/store';
import { StatusWord } from './StatusWord';
import { formatTime } from './VictimList';

export const SIGNS: { name: 'sound' | 'visual' | 'heat' | 'co2' | 'motion'; label: string }[] = [
  { name: 'sound', label: 'Sound' },
  { name: 'visual', label: 'Visual' },
  { name: 'heat', label: 'Heat' },
  { name: 'co2', label: 'CO₂' },
  { name: 'motion', label: 'Motion' },
];

interface Props {
  victim: ShownVictim;
  onSave: (patch: { notes?: string; signs_of_life?: SignsOfLife }) => void;
  onClose: () => void;
}

export function VictimSheet({ victim, onSave, onClose }: Props) {
  const [notes, setNotes] = useState(victim.notes);
  useEffect(() => setNotes(victim.notes), [victim.id, victim.notes]);
  const signs = victim.signs_of_life as Record<string, boolean | null | undefined>;
  return (
    <section className="panel sheet" aria-labelledby="sheet-title">
      <header className="panel-head">
        <h2 id="sheet-title">Victim {victim.id}</h2>
        <StatusWord status={victim.status} unsent={victim.unsent} />
        <button type="button" onClick={onClose} aria-label="Close the victim sheet">
          Close
        </button>
      </header>
      <dl className="facts">
        <dt>Position</dt>
        <dd>
          x {victim.x_m.toFixed(2)} m, y {victim.y_m.toFixed(2)} m
        </dd>
        <dt>Confidence</dt>
        <dd>{Math.round(victim.confidence * 100)} %</dd>
        <dt>Heard by</dt>
        <dd>{victim.robots.join(', ') || '—'}</dd>
        <dt>Heard</dt>
        <dd>
          {formatTime(victim.first_heard_s)} – {formatTime(victim.last_heard_s)} ({victim.observations} readings)
        </dd>
      </dl>
      <fieldset className="signs">
        <legend>Signs of life</legend>
        {SIGNS.map(({ name, label }) => (
          <label key={name}>
            <input
              type="checkbox"
              checked={signs[name] === true}
              onChange={(event) => onSave({ signs_of_life: { [name]: event.target.checked } })}
            />
            {label}
          </label>
        ))}
      </fieldset>
      <label className="notes">
        Notes
        <textarea value={notes} onChange={(event) => setNotes(event.target.value)} rows={4} maxLength={10000} />
      </label>
      <button type="button" onClick={() => onSave({ notes })} disabled={notes === victim.notes}>
        Save notes
      </button>
    </section>
  );
}
