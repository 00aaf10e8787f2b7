/** What the team hands in: every export of the session, downloaded with the operator's token. */
import { useState } from 'react';
import { EXPORTS, type ExportFile, type StationApi } from '../lib/api';

export function ExportsPanel({ api, sessionId }: { api: StationApi; sessionId: number }) {
  const [problem, setProblem] = useState<string | null>(null);
  const [busy, setBusy] = useState<ExportFile | null>(null);
  const download = async (file: ExportFile) => {
    setBusy(file);
    setProblem(null);
    try {
      const blob = await api.download(sessionId, file);
      const url = URL.createObjectURL(blob);
      const link = document.createElement('a');
      link.href = url;
      link.download = `session-${sessionId}-${file}`;
      document.body.append(link);
      link.click();
      link.remove();
      setTimeout(() => URL.revokeObjectURL(url), 60_000);
    } catch (error) {
      setProblem(`${file}: ${error instanceof Error ? error.message : String(error)}`);
    } finally {
      setBusy(null);
    }
  };
  return (
    <section className="panel exports" aria-labelledby="exports-title">
      <h2 id="exports-title">Exports</h2>
      <div className="export-buttons">
        {EXPORTS.map(({ file, label }) => (
          <button key={file} type="button" onClick={() => void download(file)} disabled={busy !== null}>
            {busy === file ? 'Preparing…' : label}
          </button>
        ))}
      </div>
      {problem && (
        <p className="error" role="alert">
          {problem}
        </p>
      )}
    </section>
  );
}
