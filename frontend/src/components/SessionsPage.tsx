/** The sessions of the station: open one, create one, or import a session bundle. */
import { type FormEvent, useCallback, useEffect, useState } from 'react';
import type { ImportedSession, SessionOut, StationApi } from '../lib/api';

interface Props {
  api: StationApi;
  onOpen: (sessionId: number) => void;
}

export function SessionsPage({ api, onOpen }: Props) {
  const [sessions, setSessions] = useState<SessionOut[] | null>(null);
  const [problem, setProblem] = useState<string | null>(null);
  const [busy, setBusy] = useState(false);
  const [name, setName] = useState('');
  const [imported, setImported] = useState<ImportedSession | null>(null);

  const refresh = useCallback(() => {
    api
      .sessions()
      .then((list) => {
        setSessions(list.sessions);
        setProblem(null);
      })
      .catch((error: unknown) => setProblem(error instanceof Error ? error.message : String(error)));
  }, [api]);
  useEffect(() => {
    refresh();
    const timer = setInterval(refresh, 3000);
    return () => clearInterval(timer);
  }, [refresh]);

  const run = async (job: () => Promise<SessionOut | ImportedSession>) => {
    setBusy(true);
    setImported(null);
    try {
      const session = await job();
      // A bundle whose recordings look miswired is imported, and said so before it opens.
      if ('warnings' in session && session.warnings.length > 0) setImported(session);
      else onOpen(session.id);
    } catch (error) {
      setProblem(error instanceof Error ? error.message : String(error));
    } finally {
      setBusy(false);
    }
  };
  const create = (event: FormEvent) => {
    event.preventDefault();
    if (name.trim()) void run(() => api.createSession(name.trim()));
  };

  return (
    <main className="sessions-page">
      <h1>Earshot</h1>
      <p className="tagline">Finding people by sound: choose a mission.</p>
      {problem && (
        <p className="error" role="alert">
          {problem}
        </p>
      )}
      <section className="panel" aria-labelledby="sessions-title">
        <h2 id="sessions-title">Sessions</h2>
        {sessions === null ? (
          <p>Loading…</p>
        ) : sessions.length === 0 ? (
          <p className="empty">No sessions yet.</p>
        ) : (
          <table className="sessions">
            <thead>
              <tr>
                <th scope="col">Session</th>
                <th scope="col">Created</th>
                <th scope="col">Measurements</th>
                <th scope="col">
                  <span className="visually-hidden">Open</span>
                </th>
              </tr>
            </thead>
            <tbody>
              {sessions.map((session) => (
                <tr key={session.id}>
                  <td>{session.name}</td>
                  <td>{new Date(session.created_at).toLocaleString()}</td>
                  <td>{session.fusion.measurements}</td>
                  <td>
                    <button type="button" onClick={() => onOpen(session.id)} aria-label={`Open ${session.name}`}>
                      Open
                    </button>
                  </td>
                </tr>
              ))}
            </tbody>
          </table>
        )}
      </section>
      <section className="panel" aria-labelledby="new-title">
        <h2 id="new-title">New session</h2>
        <form onSubmit={create} className="inline-form">
          <label>
            Name <input value={name} onChange={(event) => setName(event.target.value)} required maxLength={200} />
          </label>
          <button type="submit" disabled={busy || !name.trim()}>
            Create
          </button>
        </form>
        <label className="upload">
          Import a session bundle (.zip or .tar.gz)
          <input
            type="file"
            accept=".zip,.tar.gz,.tgz,application/zip,application/gzip"
            disabled={busy}
            onChange={(event) => {
              const file = event.target.files?.[0];
              if (file) void run(() => api.importBundle(file, file.name));
              event.target.value = '';
            }}
          />
        </label>
        {busy && <p role="status">Working…</p>}
        {imported && (
          <div className="import-warnings" role="alert" aria-labelledby="import-warnings-title">
            <h3 id="import-warnings-title">Imported “{imported.name}”, but its recordings look miswired</h3>
            <ul>
              {imported.warnings.map((warning) => (
                <li key={warning}>{warning}</li>
              ))}
            </ul>
            <button type="button" onClick={() => onOpen(imported.id)}>
              Open {imported.name}
            </button>
          </div>
        )}
      </section>
    </main>
  );
}
