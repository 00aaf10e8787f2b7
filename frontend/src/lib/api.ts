/**
 * The station's REST API (`/api`, shared-schema/openapi.json), typed from the generated
 * OpenAPI types. Every failure is an `ApiError` whose message says what the station said.
 */
import type { components } from '../generated/api';

type Schemas = components['schemas'];
export type SessionOut = Schemas['SessionOut'];
export type ImportedSession = Schemas['ImportedSession'];
export type RobotOut = Schemas['RobotOut'];
export type Victim = Schemas['Victim'];
export type ParametersOut = Schemas['ParametersOut'];
export type SignsOfLife = Schemas['SignsOfLifePatch'];

/** Exports a session offers, by file name. */
export const EXPORTS = [
  { file: 'victims.json', label: 'Victims (JSON)' },
  { file: 'pois.csv', label: 'RoboCup pois (CSV)' },
  { file: 'sheet.pdf', label: 'Victim sheet (PDF)' },
  { file: 'map.tif', label: 'Map image (TIFF)' },
  { file: 'map.tfw', label: 'Map world file (TFW)' },
  { file: 'bundle.zip', label: 'Session bundle (ZIP)' },
] as const;
export type ExportFile = (typeof EXPORTS)[number]['file'];

/** A request the station refused or could not be reached for (`status` 0). */
export class ApiError extends Error {
  override name = 'ApiError';
  constructor(
    readonly status: number,
    message: string,
  ) {
    super(message);
  }

  /** True when the station was not reached: the request may be retried as it is. */
  get unreachable(): boolean {
    return this.status === 0 || this.status === 502 || this.status === 503 || this.status === 504;
  }
}

/** The station's `detail`, pydantic's list of errors included, as one line. */
export function detailText(body: unknown): string | null {
  if (typeof body !== 'object' || body === null || !('detail' in body)) return null;
  const detail = body.detail;
  if (typeof detail === 'string') return detail;
  if (Array.isArray(detail)) {
    return detail
      .map((item: { loc?: unknown[]; msg?: unknown }) => {
        const where = Array.isArray(item.loc) ? item.loc.filter((p) => p !== 'body').join('.') : '';
        return where ? `${where}: ${String(item.msg)}` : String(item.msg);
      })
      .join('; ');
  }
  return JSON.stringify(detail);
}

/** The client of one station (`base` '' is the page's own origin). */
export class StationApi {
  constructor(
    readonly base = '',
    private readonly token: () => string | null = () => null,
  ) {}

  /** Headers every request carries (the operator token when there is one). */
  private headers(extra: Record<string, string> = {}): Record<string, string> {
    const token = this.token();
    return token ? { ...extra, Authorization: `Bearer ${token}` } : extra;
  }

  private async request<T>(method: string, path: string, body?: unknown): Promise<T> {
    const init: RequestInit = { method, headers: this.headers() };
    if (body instanceof FormData) {
      init.body = body;
    } else if (body !== undefined) {
      init.body = JSON.stringify(body);
      init.headers = this.headers({ 'Content-Type': 'application/json' });
    }
    let response: Response;
    try {
      response = await fetch(`${this.base}${path}`, init);
    } catch {
      throw new ApiError(0, 'the station cannot be reached');
    }
    const text = await response.text();
    let parsed: unknown = null;
    try {
      parsed = text ? JSON.parse(text) : null;
    } catch {
      parsed = null;
    }
    if (!response.ok) {
      throw new ApiError(
        response.status,
        detailText(parsed) ?? `${method} ${path}: ${response.status} ${response.statusText}`,
      );
    }
    return parsed as T;
  }

  sessions(): Promise<{ sessions: SessionOut[] }> {
    return this.request('GET', '/api/sessions');
  }

  createSession(name: string, settings: { team?: string; country?: string; mission?: string } = {}): Promise<SessionOut> {
    return this.request('POST', '/api/sessions', { name, settings });
  }

  /**
   * Upload a session bundle (.zip or .tar.gz); answers the new session it was replayed into,
   * with what its recordings say is miswired on a robot (`warnings`, empty when nothing is).
   */
  importBundle(file: Blob, name: string): Promise<ImportedSession> {
    const form = new FormData();
    form.append('file', file, name);
    return this.request('POST', '/api/sessions/import', form);
  }

  robots(sid: number): Promise<{ robots: RobotOut[] }> {
    return this.request('GET', `/api/sessions/${sid}/robots`);
  }

  parameters(sid: number): Promise<ParametersOut> {
    return this.request('GET', `/api/sessions/${sid}/params`);
  }

  changeParameters(sid: number, changes: Record<string, unknown>): Promise<ParametersOut> {
    return this.request('PATCH', `/api/sessions/${sid}/params`, changes);
  }

  victims(sid: number): Promise<{ victims: Victim[] }> {
    return this.request('GET', `/api/sessions/${sid}/victims`);
  }

  /** Confirm, reject or undo the last of those for one victim. */
  judge(sid: number, vid: number, verdict: 'confirm' | 'reject' | 'undo'): Promise<Victim> {
    return this.request('POST', `/api/sessions/${sid}/victims/${vid}/${verdict}`);
  }

  patchVictim(sid: number, vid: number, patch: { notes?: string; signs_of_life?: SignsOfLife }): Promise<Victim> {
    return this.request('PATCH', `/api/sessions/${sid}/victims/${vid}`, patch);
  }

  addVictim(sid: number, x_m: number, y_m: number, notes = ''): Promise<Victim> {
    return this.request('POST', `/api/sessions/${sid}/victims`, { x_m, y_m, notes });
  }

  /** The session's LADAR map image, as the station stores it (a PGM). */
  async mapImage(sid: number): Promise<ArrayBuffer> {
    return (await this.fetchFile(`/api/sessions/${sid}/map/image`, 'the map image')).arrayBuffer();
  }

  /** Fetch one export of a session (with the token: a plain link could not carry it). */
  async download(sid: number, file: ExportFile): Promise<Blob> {
    return (await this.fetchFile(`/api/sessions/${sid}/export/${file}`, file)).blob();
  }

  private async fetchFile(path: string, what: string): Promise<Response> {
    let response: Response;
    try {
      response = await fetch(`${this.base}${path}`, { headers: this.headers() });
    } catch {
      throw new ApiError(0, 'the station cannot be reached');
    }
    if (!response.ok) {
      const parsed: unknown = await response.json().catch(() => null);
      throw new ApiError(response.status, detailText(parsed) ?? `${what}: ${response.status} ${response.statusText}`);
    }
    return response;
  }

  /** The console stream's address for a session. */
  streamUrl(sid: number): string {
    const origin = this.base || window.location.origin;
    const token = this.token();
    const query = token ? `?token=${encodeURIComponent(token)}` : '';
    return `${origin.replace(/^http/, 'ws')}/ws/sessions/${sid}${query}`;
  }
}
