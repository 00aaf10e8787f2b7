/**
 * Every fusion and detection parameter, from the parameters' schema: unit, range, a
 * one-line description, a mark where it differs from the default, a reset. Changes go to
 * the station at once; a slider being dragged sends at most one change per `SLIDER_MS`.
 */
import { useEffect, useMemo, useRef, useState } from 'react';
import {
  degreesHint,
  differsFromDefault,
  GROUPS,
  type ParameterField,
  parameterFields,
  parseParameter,
  sliderStep,
} from '../lib/params';

/** The shortest time between two changes sent while a slider moves, ms. */
export const SLIDER_MS = 200;

interface Props {
  parameters: Record<string, unknown>;
  refusing: boolean;
  onChange: (changes: Record<string, unknown>) => Promise<void>;
}

export function ParamsPanel({ parameters, refusing, onChange }: Props) {
  const fields = useMemo(() => parameterFields(), []);
  const [error, setError] = useState<Record<string, string>>({});
  const waiting = useRef<Record<string, unknown>>({});
  const timer = useRef<ReturnType<typeof setTimeout> | null>(null);

  const send = (changes: Record<string, unknown>) => {
    onChange(changes).catch((failure: unknown) => {
      const text = failure instanceof Error ? failure.message : String(failure);
      setError((e) => ({ ...e, ...Object.fromEntries(Object.keys(changes).map((name) => [name, text])) }));
    });
  };
  const flush = () => {
    timer.current = null;
    const changes = waiting.current;
    waiting.current = {};
    if (Object.keys(changes).length > 0) send(changes);
  };
  /** Queue a change; `now` sends it (and anything queued) without waiting. */
  const change = (name: string, value: unknown, now: boolean) => {
    setError(({ [name]: _gone, ...rest }) => rest);
    waiting.current = { ...waiting.current, [name]: value };
    if (now) {
      if (timer.current !== null) clearTimeout(timer.current);
      flush();
    } else if (timer.current === null) {
      timer.current = setTimeout(flush, SLIDER_MS);
    }
  };
  useEffect(() => () => {
    if (timer.current !== null) clearTimeout(timer.current);
  }, []);

  const changed = fields.filter((f) => f.live && f.name in parameters && differsFromDefault(f, parameters[f.name]));
  const groups = [...GROUPS, { title: 'Other', live: true }];
  return (
    <section className="panel params" aria-labelledby="params-title">
      <header className="panel-head">
        <h2 id="params-title">Parameters</h2>
        <span role="status" className={refusing ? 'refusing' : 'fused'}>
          {refusing ? 'Re-fusing…' : 'Map up to date'}
        </span>
        <button
          type="button"
          disabled={changed.length === 0}
          onClick={() => send(Object.fromEntries(changed.map((f) => [f.name, f.default])))}
        >
          Reset all ({changed.length})
        </button>
      </header>
      {groups.map(({ title, live }) => {
        const inGroup = fields.filter((f) => f.group === title && f.name in parameters);
        if (inGroup.length === 0) return null;
        const rows = inGroup.map((field) => (
          <ParameterRow
            key={field.name}
            field={field}
            value={parameters[field.name]}
            error={error[field.name] ?? null}
            onChange={live ? change : null}
          />
        ));
        return live ? (
          <fieldset key={title} className="param-group">
            <legend>{title}</legend>
            {rows}
          </fieldset>
        ) : (
          <details key={title} className="param-group fixed">
            <summary>{title}: fixed when measured</summary>
            <p className="param-help">
              The robots computed each measurement with these; a re-fuse cannot change them. They apply when a
              recording is replayed (<code>earshot replay --set</code>).
            </p>
            {rows}
          </details>
        );
      })}
    </section>
  );
}

interface RowProps {
  field: ParameterField;
  value: unknown;
  error: string | null;
  /** Where changes go; null shows the parameter read-only. */
  onChange: ((name: string, value: unknown, now: boolean) => void) | null;
}

export function ParameterRow({ field, value, error, onChange }: RowProps) {
  const readOnly = onChange === null;
  const [text, setText] = useState(String(value));
  const [invalid, setInvalid] = useState<string | null>(null);
  useEffect(() => {
    setText(String(value));
    setInvalid(null);
  }, [value]);
  const id = `param-${field.name}`;
  const differs = differsFromDefault(field, value);
  const unit = field.unit ? ` (${field.unit})` : '';
  const commit = (raw: string, now: boolean) => {
    const parsed = parseParameter(field, raw);
    if ('error' in parsed) {
      setInvalid(parsed.error);
      return;
    }
    setInvalid(null);
    onChange?.(field.name, parsed.value, now);
  };
  const hint = degreesHint(field, value);
  const problem = invalid ?? error;
  return (
    <div className={`param${differs ? ' param-changed' : ''}`} data-param={field.name}>
      <label htmlFor={id} className="param-label">
        {field.title}
        {unit}
        {differs && (
          <span className="changed-mark" title={`default ${String(field.default)}`}>
            {' '}
            ● changed
          </span>
        )}
      </label>
      <div className="param-input">
        {field.kind === 'switch' ? (
          <input
            id={id}
            type="checkbox"
            checked={value === true}
            disabled={readOnly}
            onChange={(event) => onChange?.(field.name, event.target.checked, true)}
          />
        ) : field.kind === 'choice' ? (
          <select
            id={id}
            value={String(value)}
            disabled={readOnly}
            onChange={(event) => commit(event.target.value, true)}
          >
            {field.choices.map((choice) => (
              <option key={choice} value={choice}>
                {choice}
              </option>
            ))}
          </select>
        ) : (
          <>
            {field.minimum !== null && field.maximum !== null && (
              <input
                type="range"
                aria-label={`${field.title} slider`}
                min={field.minimum}
                max={field.maximum}
                step={sliderStep(field)}
                disabled={readOnly}
                value={Number(text) || 0}
                onChange={(event) => {
                  setText(event.target.value);
                  commit(event.target.value, false);
                }}
              />
            )}
            <input
              id={id}
              type="text"
              inputMode="decimal"
              readOnly={readOnly}
              value={text}
              aria-invalid={problem !== null}
              aria-describedby={`${id}-help`}
              onChange={(event) => setText(event.target.value)}
              onBlur={() => text !== String(value) && commit(text, true)}
              onKeyDown={(event) => {
                if (event.key === 'Enter') commit(text, true);
                if (event.key === 'Escape') setText(String(value));
              }}
            />
          </>
        )}
        <button
          type="button"
          aria-label={`Reset ${field.title} to ${String(field.default)}`}
          disabled={readOnly || !differs}
          onClick={() => onChange?.(field.name, field.default, true)}
        >
          Reset
        </button>
      </div>
      <p id={`${id}-help`} className="param-help">
        {field.description}
        {field.minimum !== null && field.maximum !== null && ` Range ${field.minimum} – ${field.maximum}.`}
        {hint && ` Now ${hint}.`}
      </p>
      {problem && (
        <p className="param-error" role="alert">
          {problem}
        </p>
      )}
    </div>
  );
}
