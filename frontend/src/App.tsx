/**
 * The console's two pages: the station's sessions (`#/`) and one open session
 * (`#/sessions/{id}`). The operator token, when the station needs one, comes from the
 * page's `?token=` or is asked for, and is kept for the browser session.
 */
import { type FormEvent, useEffect, useMemo, useState } from 'react';
import { StationApi } from './lib/api';
import { SessionsPage } from './components/SessionsPage';
import { SessionView } from './components/SessionView';

const TOKEN_KEY = 'earshot.token';

function sessionOfHash(hash: string): number | null {
  const match = /^#\/sessions\/(\d+)/.exec(hash);
  return match ? Number(match[1]) : null;
}

function initialToken(): string | null {
  const fromUrl = new URLSearchParams(window.location.search).get('token');
  if (fromUrl) sessionStorage.setItem(TOKEN_KEY, fromUrl);
  return fromUrl ?? sessionStorage.getItem(TOKEN_KEY);
}

export function App() {
  const [sessionId, setSessionId] = useState(() => sessionOfHash(window.location.hash));
  const [token, setToken] = useState(initialToken);
  const api = useMemo(() => new StationApi('', () => token), [token]);
  const [draft, setDraft] = useState('');

  useEffect(() => {
    const onHash = () => setSessionId(sessionOfHash(window.location.hash));
    window.addEventListener('hashchange', onHash);
    return () => window.removeEventListener('hashchange', onHash);
  }, []);

  const saveToken = (event: FormEvent) => {
    event.preventDefault();
    sessionStorage.setItem(TOKEN_KEY, draft);
    setToken(draft);
  };

  return (
    <>
      {sessionId === null ? (
        <SessionsPage api={api} onOpen={(id) => (window.location.hash = `#/sessions/${id}`)} />
      ) : (
        <SessionView key={sessionId} api={api} sessionId={sessionId} onLeave={() => (window.location.hash = '#/')} />
      )}
      <details className="token-form">
        <summary>Operator token{token ? ' (set)' : ''}</summary>
        <form onSubmit={saveToken}>
          <label>
            Token{' '}
            <input type="password" value={draft} onChange={(event) => setDraft(event.target.value)} autoComplete="off" />
          </label>
          <button type="submit">Use token</button>
        </form>
      </details>
    </>
  );
}
