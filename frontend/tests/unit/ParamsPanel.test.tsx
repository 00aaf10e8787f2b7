import { act, cleanup, fireEvent, render, screen } from '@testing-library/react';
import { afterEach, describe, expect, it, vi } from 'vitest';
import { ParamsPanel, SLIDER_MS } from '../../src/components/ParamsPanel';
import { parameterFields } from '../../src/lib/params';

const defaults = Object.fromEntries(parameterFields().map((f) => [f.name, f.default]));

afterEach(() => {
  cleanup();
  vi.useRealTimers();
});

function panel(parameters: Record<string, unknown> = defaults, refusing = false) {
  const changes: Record<string, unknown>[] = [];
  const onChange = vi.fn((change: Record<string, unknown>) => {
    changes.push(change);
    return Promise.resolve();
  });
  const view = render(<ParamsPanel parameters={parameters} refusing={refusing} onChange={onChange} />);
  return { changes, onChange, view };
}

describe('ParamsPanel', () => {
  it('shows every parameter with its unit and description', () => {
    const { view } = panel();
    expect(screen.getByLabelText('Energy threshold T (dBFS)')).toHaveProperty('value', '-60');
    expect(screen.getByText(/Cross-spectrum weighting/)).toBeTruthy();
    const legends = [...view.container.querySelectorAll('fieldset.param-group > legend')].map((l) => l.textContent);
    expect(legends).toEqual(['Detection', 'Sensor model', 'Grid', 'Candidates']);
    expect(screen.getByRole('status').textContent).toBe('Map up to date');
  });

  it('sends a typed value on Enter, and refuses an out-of-range one with the reason', () => {
    const { changes } = panel();
    const input = screen.getByLabelText('Touch threshold (poses)');
    fireEvent.change(input, { target: { value: '0' } });
    fireEvent.keyDown(input, { key: 'Enter' });
    expect(screen.getByRole('alert').textContent).toBe('must be at least 1 poses');
    expect(changes).toEqual([]);
    fireEvent.change(input, { target: { value: '4' } });
    fireEvent.keyDown(input, { key: 'Enter' });
    expect(changes).toEqual([{ touch_min: 4 }]);
  });

  it('coalesces a dragged slider into one change per interval', () => {
    vi.useFakeTimers();
    const { changes } = panel();
    const slider = screen.getByLabelText('Energy threshold T slider');
    for (const value of ['-59', '-58', '-57', '-50']) fireEvent.change(slider, { target: { value } });
    expect(changes).toEqual([]);
    act(() => {
      vi.advanceTimersByTime(SLIDER_MS);
    });
    expect(changes).toEqual([{ energy_threshold_dbfs: -50 }]);
  });

  it('marks values that differ from the default and resets them', () => {
    const { changes } = panel({ ...defaults, sensor_model: 'paper', touch_min: 5 });
    expect(screen.getAllByText(/changed/).length).toBe(2);
    fireEvent.click(screen.getByRole('button', { name: 'Reset Sensor model to log-odds' }));
    expect(changes).toEqual([{ sensor_model: 'log-odds' }]);
    fireEvent.click(screen.getByRole('button', { name: 'Reset all (2)' }));
    expect(changes[1]).toEqual({ sensor_model: 'log-odds', touch_min: 2 });
    expect(screen.getByRole('button', { name: 'Reset Cell size to 0.05' })).toHaveProperty('disabled', true);
  });

  it('shows the delay estimation as fixed: disabled, and not part of Reset all', () => {
    const { changes } = panel({ ...defaults, weighting: 'scot', touch_min: 5 });
    expect(screen.getByText('Delay estimation: fixed when measured')).toBeTruthy();
    expect(screen.getByLabelText(/^Weighting/)).toHaveProperty('disabled', true);
    expect(screen.getByLabelText('FFT frame (s)')).toHaveProperty('readOnly', true);
    expect(screen.getByLabelText(/^Touch threshold .poses.( ● changed)?$/)).toHaveProperty('readOnly', false);
    fireEvent.click(screen.getByRole('button', { name: 'Reset all (1)' }));
    expect(changes).toEqual([{ touch_min: 2 }]);
  });

  it('says when the station is re-fusing', () => {
    panel(defaults, true);
    expect(screen.getByRole('status').textContent).toBe('Re-fusing…');
  });

  it('shows the station refusing a change beside the parameter', async () => {
    const onChange = vi.fn(() => Promise.reject(new Error('cell_m: these parameters make a grid too large')));
    render(<ParamsPanel parameters={defaults} refusing={false} onChange={onChange} />);
    const input = screen.getByLabelText('Cell size (m)');
    fireEvent.change(input, { target: { value: '0.01' } });
    fireEvent.keyDown(input, { key: 'Enter' });
    expect((await screen.findByRole('alert')).textContent).toMatch(/grid too large/);
  });
});
