/**
 * The map: the LADAR occupancy map, the sound heatmap and the touch-count and
 * triangulation layers drawn from pixel buffers updated in place by the grid's frames,
 * robots with their trails and latest bearing rays, and the victims as numbered markers.
 * Drag to pan; wheel, pinch or the buttons to zoom.
 */
import { type PointerEvent as ReactPointerEvent, useCallback, useEffect, useMemo, useRef, useState } from 'react';
import type { LadarMapOut } from '../lib/contracts';
import { heatGradient } from '../lib/colour';
import { mapThresholds, occupancyPixels, parsePgm } from '../lib/ladar';
import { LayerPixels } from '../lib/paint';
import type { ConsoleStore, ConsoleState, ShownVictim } from '../lib/store';
import { type Extent, fitTo, panBy, scaleBar, toMap, toScreen, type View, zoomAt } from '../lib/view';
import { measure } from '../lib/timing';
import { StatusWord } from './StatusWord';
import { VERDICTS } from './VictimList';

export interface MapLayers {
  ladar: boolean;
  heat: boolean;
  touches: boolean;
  triangulation: boolean;
  robots: boolean;
  rays: boolean;
  victims: boolean;
}

export const LAYER_NAMES: Record<keyof MapLayers, string> = {
  ladar: 'LADAR map',
  heat: 'Sound heatmap',
  touches: 'Touch count',
  triangulation: 'True triangulation',
  robots: 'Robots and trails',
  rays: 'Bearing rays',
  victims: 'Victims',
};

interface Props {
  store: ConsoleStore;
  state: ConsoleState;
  victims: ShownVictim[];
  layers: MapLayers;
  /** Fetch the LADAR map's image (the station's PGM). */
  loadMapImage: () => Promise<ArrayBuffer>;
  onSelect: (victimId: number | null) => void;
  onJudge: (victimId: number, verdict: 'confirm' | 'reject') => void;
  onOpenSheet: (victimId: number) => void;
  onAddVictim: (x_m: number, y_m: number) => void;
}

interface Raster {
  canvas: HTMLCanvasElement;
  context: CanvasRenderingContext2D;
  image: ImageData;
}

function raster(pixels: Uint8ClampedArray<ArrayBuffer>, width: number, height: number): Raster {
  const canvas = document.createElement('canvas');
  canvas.width = width;
  canvas.height = height;
  const context = canvas.getContext('2d');
  if (context === null) throw new Error('this browser gives no 2D canvas');
  const image = new ImageData(pixels, width, height);
  context.putImageData(image, 0, 0);
  return { canvas, context, image };
}

const STATUS_COLOURS: Record<ShownVictim['status'], string> = {
  candidate: '#f2b134',
  confirmed: '#3ddc84',
  rejected: '#8a96a3',
};

function ladarExtent(map: LadarMapOut): Extent {
  const [x, y] = map.origin_m;
  return { minX_m: x, minY_m: y, maxX_m: x + map.width * map.resolution_m, maxY_m: y + map.height * map.resolution_m };
}

export function MapView({ store, state, victims, layers, loadMapImage, onSelect, onJudge, onOpenSheet, onAddVictim }: Props) {
  const canvasRef = useRef<HTMLCanvasElement | null>(null);
  const boxRef = useRef<HTMLDivElement | null>(null);
  const [view, setView] = useState<View>({ scale: 40, centreX_m: 0, centreY_m: 0, width: 800, height: 600 });
  const viewRef = useRef(view);
  viewRef.current = view;
  const [cursor, setCursor] = useState<[number, number] | null>(null);
  const [addAt, setAddAt] = useState<[number, number] | null>(null);
  const fitted = useRef(false);
  const pixels = useRef<{ layer: LayerPixels; heat: Raster; touches: Raster; triangulation: Raster } | null>(null);
  const ladar = useRef<{ key: string; raster: Raster } | null>(null);
  const frame = useRef<number | null>(null);
  const drawRef = useRef<() => void>(() => {});

  const grid = state.grid;
  const extent = useMemo<Extent | null>(() => {
    if (state.map !== null) return ladarExtent(state.map);
    if (grid === null) return null;
    const g = grid.geometry;
    return { minX_m: g.origin_x_m, minY_m: g.origin_y_m, maxX_m: g.origin_x_m + g.width * g.cell_m, maxY_m: g.origin_y_m + g.height * g.cell_m };
  }, [state.map, grid]);

  const requestDraw = useCallback(() => {
    if (frame.current !== null) return;
    frame.current = requestAnimationFrame(() => {
      frame.current = null;
      drawRef.current();
    });
  }, []);

  // The grid's pixel buffers: rebuilt for each snapshot, repainted per changed rectangle.
  useEffect(() => {
    const rebuild = () => {
      const current = store.getState().grid;
      if (current === null) {
        pixels.current = null;
        return;
      }
      const layer = new LayerPixels(current);
      const { width, height } = current.geometry;
      layer.paint({ row0: 0, col0: 0, rows: height, cols: width });
      pixels.current = {
        layer,
        heat: raster(layer.heat, width, height),
        touches: raster(layer.touches, width, height),
        triangulation: raster(layer.triangulation, width, height),
      };
    };
    rebuild();
    requestDraw();
    return store.onCells((rect) => {
      if (rect === null || pixels.current === null) {
        rebuild();
      } else {
        const p = pixels.current;
        const changed = p.layer.paint(rect);
        for (const r of [p.heat, p.touches, p.triangulation]) {
          r.context.putImageData(r.image, 0, 0, changed.x, changed.y, changed.width, changed.height);
        }
      }
      requestDraw();
    });
  }, [store, requestDraw]);

  // The LADAR map's image, decoded once per loaded map.
  useEffect(() => {
    const map = state.map;
    if (map === null) {
      ladar.current = null;
      return;
    }
    const key = `${map.image_url}@${map.loaded_at}`;
    if (ladar.current?.key === key) return;
    let cancelled = false;
    loadMapImage()
      .then((buffer) => {
        if (cancelled) return;
        const image = parsePgm(new Uint8Array(buffer));
        const rgba = occupancyPixels(image, mapThresholds(map.yaml_text));
        ladar.current = { key, raster: raster(rgba, image.width, image.height) };
        requestDraw();
      })
      .catch((error: unknown) => store.notify('error', `LADAR map: ${error instanceof Error ? error.message : String(error)}`));
    return () => {
      cancelled = true;
    };
  }, [state.map, loadMapImage, store, requestDraw]);

  // The canvas follows its box's size.
  useEffect(() => {
    const box = boxRef.current;
    if (box === null) return;
    const observer = new ResizeObserver(() => {
      const { clientWidth: width, clientHeight: height } = box;
      setView((v) => ({ ...v, width, height }));
    });
    observer.observe(box);
    return () => observer.disconnect();
  }, []);

  // Fit the map the first time there is something to show.
  useEffect(() => {
    if (!fitted.current && extent !== null && view.width > 0) {
      fitted.current = true;
      setView((v) => fitTo(v, extent));
    }
  }, [extent, view.width]);

  // A victim selected in the list is brought into view.
  const selectedVictim = victims.find((victim) => victim.id === state.selected) ?? null;
  const selectedRef = useRef(selectedVictim);
  selectedRef.current = selectedVictim;
  // Only a new selection moves the view, not the victim's updates while it is selected.
  useEffect(() => {
    const victim = selectedRef.current;
    if (victim === null) return;
    const v = viewRef.current;
    const [x, y] = toScreen(v, victim.x_m, victim.y_m);
    if (x < 40 || y < 40 || x > v.width - 40 || y > v.height - 40) {
      setView({ ...v, centreX_m: victim.x_m, centreY_m: victim.y_m });
    }
  }, [state.selected]);

  drawRef.current = () => {
    const canvas = canvasRef.current;
    if (canvas === null) return;
    const started = performance.now();
    const v = viewRef.current;
    const dpr = window.devicePixelRatio || 1;
    const w = Math.round(v.width * dpr);
    const h = Math.round(v.height * dpr);
    if (canvas.width !== w || canvas.height !== h) {
      canvas.width = w;
      canvas.height = h;
    }
    const ctx = canvas.getContext('2d');
    if (ctx === null) return;
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.fillStyle = '#0b0f14';
    ctx.fillRect(0, 0, w, h);
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.imageSmoothingEnabled = false;
    const s = store.getState();
    const place = (r: Raster, e: Extent) => {
      const [x0, y0] = toScreen(v, e.minX_m, e.maxY_m);
      ctx.drawImage(r.canvas, x0, y0, (e.maxX_m - e.minX_m) * v.scale, (e.maxY_m - e.minY_m) * v.scale);
    };
    if (layers.ladar && ladar.current !== null && s.map !== null) place(ladar.current.raster, ladarExtent(s.map));
    const p = pixels.current;
    if (p !== null && s.grid !== null) {
      const g = s.grid.geometry;
      const e = { minX_m: g.origin_x_m, minY_m: g.origin_y_m, maxX_m: g.origin_x_m + g.width * g.cell_m, maxY_m: g.origin_y_m + g.height * g.cell_m };
      if (layers.touches) place(p.touches, e);
      if (layers.heat) place(p.heat, e);
      if (layers.triangulation) place(p.triangulation, e);
    }
    if (layers.rays) {
      const range = typeof s.fusedParameters.reliable_range_m === 'number' ? s.fusedParameters.reliable_range_m : 5;
      ctx.lineWidth = 1.5;
      ctx.strokeStyle = 'rgba(120, 200, 255, 0.75)';
      ctx.setLineDash([6, 4]);
      for (const rays of Object.values(s.rays)) {
        const [x0, y0] = toScreen(v, rays.x_m, rays.y_m);
        for (const pair of rays.directions_rad) {
          for (const direction of pair) {
            const [x1, y1] = toScreen(v, rays.x_m + range * Math.cos(direction), rays.y_m + range * Math.sin(direction));
            ctx.beginPath();
            ctx.moveTo(x0, y0);
            ctx.lineTo(x1, y1);
            ctx.stroke();
          }
        }
      }
      ctx.setLineDash([]);
    }
    if (layers.robots) {
      for (const [name, trail] of Object.entries(s.trails)) {
        ctx.strokeStyle = 'rgba(180, 140, 255, 0.8)';
        ctx.lineWidth = 2;
        ctx.beginPath();
        trail.forEach((point, i) => {
          const [x, y] = toScreen(v, point.x_m, point.y_m);
          if (i === 0) ctx.moveTo(x, y);
          else ctx.lineTo(x, y);
        });
        ctx.stroke();
        const pose = s.robots[name]?.last_pose;
        if (pose) {
          const [x, y] = toScreen(v, pose.x_m, pose.y_m);
          ctx.save();
          ctx.translate(x, y);
          ctx.rotate(-pose.yaw_rad);
          ctx.fillStyle = '#b48cff';
          ctx.strokeStyle = '#0b0f14';
          ctx.beginPath();
          ctx.moveTo(14, 0);
          ctx.lineTo(-8, 8);
          ctx.lineTo(-4, 0);
          ctx.lineTo(-8, -8);
          ctx.closePath();
          ctx.fill();
          ctx.stroke();
          ctx.restore();
          ctx.fillStyle = '#e6e0ff';
          ctx.font = '12px system-ui, sans-serif';
          ctx.fillText(name, x + 12, y - 10);
        }
      }
    }
    measure('earshot:draw', started);
  };

  useEffect(() => {
    requestDraw();
  }, [view, layers, state.trails, state.rays, state.robots, state.map, state.grid, requestDraw]);

  useEffect(() => () => {
    if (frame.current !== null) cancelAnimationFrame(frame.current);
  }, []);

  // Pointer gestures: one pointer pans, two pinch; a click without a drag selects or adds.
  const pointers = useRef(new Map<number, { x: number; y: number }>());
  const dragged = useRef(0);
  const localPoint = (event: { clientX: number; clientY: number }): [number, number] => {
    const rect = boxRef.current?.getBoundingClientRect();
    return [event.clientX - (rect?.left ?? 0), event.clientY - (rect?.top ?? 0)];
  };
  const onPointerDown = (event: ReactPointerEvent<HTMLCanvasElement>) => {
    event.currentTarget.setPointerCapture(event.pointerId);
    const [x, y] = localPoint(event);
    pointers.current.set(event.pointerId, { x, y });
    dragged.current = 0;
  };
  const onPointerMove = (event: ReactPointerEvent<HTMLCanvasElement>) => {
    const [x, y] = localPoint(event);
    setCursor(toMap(viewRef.current, x, y));
    const previous = pointers.current.get(event.pointerId);
    if (previous === undefined) return;
    const others = [...pointers.current.entries()].filter(([id]) => id !== event.pointerId);
    if (others.length === 1) {
      const other = others[0]![1];
      const before = Math.hypot(previous.x - other.x, previous.y - other.y);
      const after = Math.hypot(x - other.x, y - other.y);
      if (before > 0) setView((v) => zoomAt(v, after / before, (x + other.x) / 2, (y + other.y) / 2));
    } else {
      setView((v) => panBy(v, x - previous.x, y - previous.y));
    }
    dragged.current += Math.hypot(x - previous.x, y - previous.y);
    pointers.current.set(event.pointerId, { x, y });
  };
  const onPointerUp = (event: ReactPointerEvent<HTMLCanvasElement>) => {
    const wasDown = pointers.current.delete(event.pointerId);
    if (wasDown && pointers.current.size === 0 && dragged.current < 4) {
      const [x, y] = localPoint(event);
      if (state.selected !== null) {
        onSelect(null);
      } else {
        setAddAt(toMap(viewRef.current, x, y));
      }
    }
  };
  useEffect(() => {
    const canvas = canvasRef.current;
    if (canvas === null) return;
    const onWheel = (event: WheelEvent) => {
      event.preventDefault();
      const [x, y] = localPoint(event);
      setView((v) => zoomAt(v, Math.exp(-event.deltaY * 0.0015), x, y));
    };
    canvas.addEventListener('wheel', onWheel, { passive: false });
    return () => canvas.removeEventListener('wheel', onWheel);
  }, []);

  const bar = scaleBar(view);
  const selected = selectedVictim;
  const bounds = grid?.valueBounds ?? null;

  return (
    <div className="map" ref={boxRef}>
      <canvas
        ref={canvasRef}
        className="map-canvas"
        data-testid="map-canvas"
        aria-label="Sound map"
        role="img"
        style={{ width: '100%', height: '100%' }}
        onPointerDown={onPointerDown}
        onPointerMove={onPointerMove}
        onPointerUp={onPointerUp}
        onPointerCancel={(event) => pointers.current.delete(event.pointerId)}
        onPointerLeave={() => setCursor(null)}
      />
      {layers.victims &&
        victims.map((victim) => {
          const [x, y] = toScreen(view, victim.x_m, victim.y_m);
          if (x < -40 || y < -40 || x > view.width + 40 || y > view.height + 40) return null;
          const label = victim.provisional ? '+' : String(victim.id);
          return (
            <button
              key={victim.id}
              type="button"
              className={`marker marker-${victim.status}${victim.id === state.selected ? ' selected' : ''}`}
              style={{ left: x, top: y, borderColor: STATUS_COLOURS[victim.status] }}
              aria-label={`Victim ${label}, ${victim.status}, confidence ${Math.round(victim.confidence * 100)} %`}
              aria-pressed={victim.id === state.selected}
              onClick={() => onSelect(victim.id === state.selected ? null : victim.id)}
            >
              <span className="marker-number" style={{ background: STATUS_COLOURS[victim.status] }}>
                {label}
              </span>
              <span className="marker-status">{victim.status}</span>
            </button>
          );
        })}
      {selected !== null &&
        (() => {
          const [x, y] = toScreen(view, selected.x_m, selected.y_m);
          return (
            <div className="popup" role="dialog" aria-label={`Victim ${selected.id}`} style={popupPlace(view, x, y)}>
              <strong>Victim {selected.id}</strong> <StatusWord status={selected.status} unsent={selected.unsent} />
              <div className="popup-line">
                ({selected.x_m.toFixed(2)}, {selected.y_m.toFixed(2)}) m · confidence {Math.round(selected.confidence * 100)} %
              </div>
              <div className="popup-actions">
                {VERDICTS.map(({ verdict, label }) => (
                  <button
                    key={verdict}
                    type="button"
                    onClick={() => onJudge(selected.id, verdict)}
                    disabled={selected.provisional}
                  >
                    {label}
                  </button>
                ))}
                <button type="button" onClick={() => onOpenSheet(selected.id)} disabled={selected.provisional}>
                  Victim sheet
                </button>
              </div>
            </div>
          );
        })()}
      {addAt !== null &&
        (() => {
          const [x, y] = toScreen(view, addAt[0], addAt[1]);
          return (
            <div className="popup" role="dialog" aria-label="Add a victim" style={popupPlace(view, x, y)}>
              <div className="popup-line">
                ({addAt[0].toFixed(2)}, {addAt[1].toFixed(2)}) m
              </div>
              <div className="popup-actions">
                <button
                  type="button"
                  onClick={() => {
                    onAddVictim(addAt[0], addAt[1]);
                    setAddAt(null);
                  }}
                >
                  Add victim here
                </button>
                <button type="button" onClick={() => setAddAt(null)}>
                  Cancel
                </button>
              </div>
            </div>
          );
        })()}
      <div className="map-tools" role="toolbar" aria-label="Map view">
        <button type="button" aria-label="Zoom in" onClick={() => setView((v) => zoomAt(v, 1.5, v.width / 2, v.height / 2))}>
          +
        </button>
        <button type="button" aria-label="Zoom out" onClick={() => setView((v) => zoomAt(v, 1 / 1.5, v.width / 2, v.height / 2))}>
          −
        </button>
        <button type="button" aria-label="Fit to map" onClick={() => extent && setView((v) => fitTo(v, extent))}>
          Fit
        </button>
      </div>
      <div className="map-foot">
        <div className="scale-bar" aria-label={`Scale bar ${bar.label}`}>
          <div className="scale-bar-line" style={{ width: bar.px }} />
          <span>{bar.label}</span>
        </div>
        <output className="cursor" aria-label="Cursor position">
          {cursor ? cursorText(cursor, grid) : '—'}
        </output>
        {bounds && <HeatLegend low={bounds[0]} high={bounds[1]} />}
      </div>
      {state.connection !== 'live' && state.grid !== null && (
        <div className="stale" role="status">
          Not live: map as of {state.lastHeardAt ? new Date(state.lastHeardAt).toLocaleTimeString() : 'unknown'}
        </div>
      )}
    </div>
  );
}

function HeatLegend({ low, high }: { low: number; high: number }) {
  const zero = Math.min(1, Math.max(0, (0 - low) / (high - low)));
  return (
    <figure className="legend" aria-label={`Sound evidence from ${low} to ${high}`}>
      <div className="legend-bar" style={{ background: heatGradient(low, high) }} />
      <figcaption className="legend-ticks">
        <span>{formatTick(low)} not there</span>
        <span className="legend-zero" style={{ left: `${zero * 100}%` }}>
          0
        </span>
        <span>{formatTick(high)} source</span>
      </figcaption>
    </figure>
  );
}

/** The popup's size, px, as the stylesheet lays it out (about). */
const POPUP_W_PX = 260;
const POPUP_H_PX = 120;

/** Where a popup for the point (x, y) goes: beside it, flipped to stay inside the view. */
export function popupPlace(view: View, x: number, y: number): { left: number; top: number } {
  const gap = 16;
  const left = x + gap + POPUP_W_PX <= view.width ? x + gap : Math.max(4, x - gap - POPUP_W_PX);
  const top = y + gap + POPUP_H_PX <= view.height ? y + gap : Math.max(4, y - gap - POPUP_H_PX);
  return { left, top };
}

/** The cursor's position, and the grid's layers under it. */
function cursorText([x_m, y_m]: [number, number], grid: ConsoleState['grid']): string {
  const where = `x ${x_m.toFixed(2)} m, y ${y_m.toFixed(2)} m`;
  const cell = grid?.cellAt(x_m, y_m);
  if (!grid || !cell) return where;
  const i = cell.row * grid.geometry.width + cell.col;
  return `${where} · evidence ${grid.layers.value[i]!.toFixed(2)} · ${grid.layers.touches[i]} touches`;
}

function formatTick(value: number): string {
  return Math.abs(value) >= 10 ? value.toFixed(0) : value.toFixed(2).replace(/\.?0+$/, '');
}
