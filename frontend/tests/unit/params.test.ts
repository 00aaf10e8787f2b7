import { describe, expect, it } from 'vitest';
import schema from '../../../shared-schema/parameters.schema.json';
import { degreesHint, differsFromDefault, parameterFields, parseParameter, sliderStep } from '../../src/lib/params';

const fields = parameterFields();
const field = (name: string) => {
  const found = fields.find((f) => f.name === name);
  if (!found) throw new Error(`no field ${name}`);
  return found;
};

describe('parameterFields', () => {
  it('offers every parameter of the schema, each with its unit, range and description', () => {
    expect(fields.map((f) => f.name).sort()).toEqual(Object.keys(schema.properties).sort());
    for (const f of fields) expect(f.description.length).toBeGreaterThan(10);
    expect(field('energy_threshold_dbfs')).toMatchObject({ unit: 'dBFS', minimum: -160, maximum: 0, default: -60, kind: 'number' });
    expect(field('sensor_model')).toMatchObject({ kind: 'choice', choices: ['paper', 'log-odds', 'soft'] });
    expect(field('touch_min')).toMatchObject({ kind: 'integer', group: 'Candidates' });
    expect(fields.filter((f) => f.group === 'Other')).toEqual([]);
    expect(field('require_triangulation')).toMatchObject({ kind: 'switch', default: true });
  });

  it('puts a parameter the panel does not know under Other, last', () => {
    const extra = parameterFields({
      properties: { ...schema.properties, brand_new_s: { type: 'number', description: 'new', default: 1 } },
    });
    expect(extra.at(-1)).toMatchObject({ name: 'brand_new_s', group: 'Other' });
  });

  it('takes exclusive bounds as bounds the value may not reach', () => {
    const [f] = parameterFields({ properties: { p: { type: 'number', exclusiveMinimum: 0, maximum: 1, default: 0.5 } } });
    expect(parseParameter(f!, '0')).toEqual({ error: 'must be above 0' });
    expect(parseParameter(f!, '0.001')).toEqual({ value: 0.001 });
  });
});

describe('parseParameter', () => {
  it('accepts a number in range and refuses one outside, saying the bound with its unit', () => {
    const t = field('energy_threshold_dbfs');
    expect(parseParameter(t, ' -45.5 ')).toEqual({ value: -45.5 });
    expect(parseParameter(t, '3')).toEqual({ error: 'must be at most 0 dBFS' });
    expect(parseParameter(t, '-200')).toEqual({ error: 'must be at least -160 dBFS' });
    expect(parseParameter(t, 'loud')).toEqual({ error: 'enter a number' });
    expect(parseParameter(t, '')).toEqual({ error: 'enter a number' });
  });

  it('refuses a fraction for an integer and a choice not offered', () => {
    expect(parseParameter(field('touch_min'), '2.5')).toEqual({ error: 'enter a whole number' });
    expect(parseParameter(field('sensor_model'), 'magic')).toEqual({ error: 'choose one of paper, log-odds, soft' });
    expect(parseParameter(field('sensor_model'), 'soft')).toEqual({ value: 'soft' });
  });
});

describe('the panel helpers', () => {
  it('marks only values that differ from the default', () => {
    expect(differsFromDefault(field('cell_m'), 0.05)).toBe(false);
    expect(differsFromDefault(field('cell_m'), 0.1)).toBe(true);
    expect(differsFromDefault(field('sensor_model'), 'log-odds')).toBe(false);
    expect(differsFromDefault(field('sensor_model'), 'paper')).toBe(true);
  });

  it('steps sliders by whole numbers for integers and finely for numbers', () => {
    expect(sliderStep(field('touch_min'))).toBe(1);
    expect(sliderStep(field('energy_threshold_dbfs'))).toBeCloseTo(0.8);
  });

  it('shows angles in degrees beside radians', () => {
    expect(degreesHint(field('sector_width_rad'), Math.PI / 24)).toBe('7.5°');
    expect(degreesHint(field('cell_m'), 0.05)).toBeNull();
  });
});
