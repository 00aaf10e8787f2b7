/**
 * One open session: the live map with its layers, the victims, the parameters, the robots
 * and the exports. Owns the session's store, its stream and its decision outbox.
 */
import { useCallback, useEffect, useMemo, useState, useSyncExternalStore } from 'react';
import type { SignsOfLife, StationApi, Victim } from '../lib/api';
import { StationLink } from '../lib/link';
import { type Decision, Outbox } from '../lib/outbox';
import { ConsoleStore, type ConsoleState, shownVictims } from '../lib/store';
import { ExportsPanel } from './ExportsPanel';
import { LAYER_NAMES, type MapLayers, MapView } from './MapView';
import { ParamsPanel } from './ParamsPanel';
import { RobotsPanel } from './RobotsPanel';
import { VictimList } from './VictimList';
import { VictimSheet } from './VictimSheet';

type Tab = 'victims' | 'parameters' | 'mission';

const INITIAL_LAYERS: MapLayers = {
  ladar: true,
  heat: true,
  touches: false,
  triangulation: false,
  robots: true,
  rays: true,
  victims: true,
};

interface Props {
  api: StationApi;
  sessionId: number;
  onLeave: () => void;
}

export function SessionView({ api, sessionId, onLeave }: Props) {
  // The view is keyed by its session: one store for its lifetime.
  const [store] = useState(() => new ConsoleStore());
  const state = useSyncExternalStore(store.subscribe, store.getState);
  const [layers, setLayers] = useState(INITIAL_LAYERS);
  const [tab, setTab] = useState<Tab>('victims');
  const [sheet, setSheet] = useState<number | null>(null);

  // The console's verdicts outlive a reload (in this tab), so that Undo still works.
  const verdictsKey = `earshot.verdicts.${sessionId}`;
  useEffect(() => {
    try {
      const kept: unknown = JSON.parse(sessionStorage.getItem(verdictsKey) ?? '[]');
      if (Array.isArray(kept)) store.restoreVerdicts(kept as ConsoleState['verdicts']);
    } catch {
      // Nothing usable kept: Undo starts empty.
    }
  }, [store, verdictsKey]);
  useEffect(() => {
    sessionStorage.setItem(verdictsKey, JSON.stringify(state.verdicts));
  }, [state.verdicts, verdictsKey]);

  const outbox = useMemo(
    () =>
      new Outbox(api, typeof localStorage === 'undefined' ? null : localStorage, {
        changed: (queue) => store.setPending(queue),
        sent: (_item, victim: Victim) => store.victimUpdated(victim),
        refused: (item, reason) => store.notify('error', `A decision was refused: ${reason} (${describe(item.decision)})`),
      }),
    [api, store],
  );

  useEffect(() => {
    store.setPending(outbox.pending);
    const link = new StationLink(api.streamUrl(sessionId), store, () => void outbox.flush());
    link.open();
    // Decisions kept while the station was away go out as soon as it answers again.
    const retry = setInterval(() => void outbox.flush(), 3000);
    return () => {
      clearInterval(retry);
      link.close();
    };
  }, [api, sessionId, store, outbox]);

  const { victims: listed, pending, session } = state;
  const victims = useMemo(() => shownVictims({ victims: listed, pending, session }), [listed, pending, session]);

  const decide = useCallback((decision: Decision) => outbox.push(sessionId, decision), [outbox, sessionId]);
  const judge = useCallback(
    (victimId: number, verdict: 'confirm' | 'reject') => {
      decide({ kind: verdict, victimId });
      store.recordVerdict(victimId, verdict);
    },
    [decide, store],
  );
  const undo = useCallback(() => {
    const last = store.takeVerdict();
    if (last !== null) decide({ kind: 'undo', victimId: last.victimId });
  }, [decide, store]);
  const patch = (victimId: number, change: { notes?: string; signs_of_life?: SignsOfLife }) =>
    decide({ kind: 'patch', victimId, ...change });

  const changeParameters = useCallback(
    async (changes: Record<string, unknown>) => {
      await api.changeParameters(sessionId, changes);
    },
    [api, sessionId],
  );
  const loadMapImage = useCallback(() => api.mapImage(sessionId), [api, sessionId]);

  // Keys: ↑/↓ select, C confirm, R reject, U (or Ctrl+Z) undo, S sheet, Esc close.
  useEffect(() => {
    const onKey = (event: KeyboardEvent) => {
      const target = event.target as HTMLElement | null;
      if (target && ['INPUT', 'TEXTAREA', 'SELECT'].includes(target.tagName)) return;
      const key = event.key.toLowerCase();
      const selected = store.getState().selected;
      const list = shownVictims(store.getState()).filter((v) => !v.provisional);
      const at = list.findIndex((v) => v.id === selected);
      if (key === 'arrowdown' || key === 'arrowup' || key === 'j' || key === 'k') {
        if (list.length === 0) return;
        const step = key === 'arrowdown' || key === 'j' ? 1 : -1;
        const next = list[(at + step + list.length) % list.length] ?? list[0]!;
        store.select(next.id);
        event.preventDefault();
      } else if (key === 'c' && selected !== null && !event.ctrlKey) {
        judge(selected, 'confirm');
      } else if (key === 'r' && selected !== null && !event.ctrlKey) {
        judge(selected, 'reject');
      } else if (key === 'u' || (key === 'z' && (event.ctrlKey || event.metaKey))) {
        undo();
        event.preventDefault();
      } else if (key === 's' && selected !== null) {
        setSheet(selected);
        setTab('victims');
      } else if (key === 'escape') {
        setSheet(null);
        store.select(null);
      }
    };
    window.addEventListener('keydown', onKey);
    return () => window.removeEventListener('keydown', onKey);
  }, [store, judge, undo]);

  const sheetVictim = victims.find((v) => v.id === sheet) ?? null;
  const robots = Object.values(state.robots);
  const connectionText = { connecting: 'Connecting…', live: 'Live', offline: 'Offline: reconnecting' }[state.connection];

  return (
    <div className="console">
      <header className="topbar">
        <button type="button" onClick={onLeave}>
          Sessions
        </button>
        <h1>{state.session?.name ?? `Session ${sessionId}`}</h1>
        <span className={`connection connection-${state.connection}`} role="status" aria-label="Connection">
          {connectionText}
        </span>
        {state.pending.length > 0 && (
          <span className="pending" role="status">
            {state.pending.length} decision{state.pending.length === 1 ? '' : 's'} waiting to be sent
          </span>
        )}
        <span className="robot-count">
          {robots.length} robot{robots.length === 1 ? '' : 's'} · {victims.length} on the list
        </span>
      </header>
      <div className="notices" aria-live="polite">
        {state.notices.map((notice) => (
          <p key={notice.id} className={`notice notice-${notice.level}`} role={notice.level === 'error' ? 'alert' : 'status'}>
            {notice.text}{' '}
            <button type="button" onClick={() => store.dismiss(notice.id)} aria-label="Dismiss">
              ×
            </button>
          </p>
        ))}
      </div>
      <div className="workspace">
        <div className="map-column">
          <fieldset className="layers">
            <legend>Layers</legend>
            {(Object.keys(LAYER_NAMES) as (keyof MapLayers)[]).map((name) => (
              <label key={name}>
                <input
                  type="checkbox"
                  checked={layers[name]}
                  onChange={(event) => setLayers((l) => ({ ...l, [name]: event.target.checked }))}
                />
                {LAYER_NAMES[name]}
              </label>
            ))}
          </fieldset>
          <MapView
            store={store}
            state={state}
            victims={victims}
            layers={layers}
            loadMapImage={loadMapImage}
            onSelect={(id) => store.select(id)}
            onJudge={judge}
            onOpenSheet={(id) => {
              setSheet(id);
              setTab('victims');
            }}
            onAddVictim={(x_m, y_m) => decide({ kind: 'add', x_m, y_m, notes: 'Added by hand at the station.' })}
          />
        </div>
        <aside className="sidebar">
          <div role="tablist" aria-label="Panels" className="tabs">
            {(['victims', 'parameters', 'mission'] as const).map((name) => (
              <button
                key={name}
                type="button"
                role="tab"
                aria-selected={tab === name}
                aria-controls={`tab-${name}`}
                onClick={() => setTab(name)}
              >
                {{ victims: 'Victims', parameters: 'Parameters', mission: 'Robots & exports' }[name]}
              </button>
            ))}
          </div>
          <div id={`tab-${tab}`} role="tabpanel" className="tab-body">
            {tab === 'victims' && (
              <>
                {sheetVictim && (
                  <VictimSheet victim={sheetVictim} onSave={(change) => patch(sheetVictim.id, change)} onClose={() => setSheet(null)} />
                )}
                <VictimList
                  victims={victims}
                  selected={state.selected}
                  onSelect={(id) => store.select(id)}
                  onJudge={judge}
                  onOpenSheet={setSheet}
                  onUndo={undo}
                  canUndo={state.verdicts.length > 0}
                />
              </>
            )}
            {tab === 'parameters' && (
              <ParamsPanel parameters={state.parameters} refusing={state.refusing} onChange={changeParameters} />
            )}
            {tab === 'mission' && (
              <>
                <RobotsPanel robots={robots} />
                <ExportsPanel api={api} sessionId={sessionId} />
              </>
            )}
          </div>
        </aside>
      </div>
    </div>
  );
}

function describe(decision: Decision): string {
  return decision.kind === 'add'
    ? `add a victim at (${decision.x_m.toFixed(2)}, ${decision.y_m.toFixed(2)})`
    : `${decision.kind} victim ${decision.victimId}`;
}
