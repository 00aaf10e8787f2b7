/**
 * The parameter panel's fields, read from the parameters' JSON Schema (units, ranges,
 * one-line descriptions, defaults), and the checking of what the operator types.
 */
import schema from '../../../shared-schema/parameters.schema.json';

export type ParameterValue = number | string | boolean;

export interface ParameterField {
  name: string;
  title: string;
  description: string;
  unit: string;
  kind: 'number' | 'integer' | 'choice' | 'switch';
  default: ParameterValue;
  minimum: number | null;
  maximum: number | null;
  /** A bound that the value may not reach (JSON Schema's exclusive bounds). */
  exclusive: { minimum: boolean; maximum: boolean };
  choices: string[];
  group: string;
  /** A change re-fuses the map (see `GROUPS`). */
  live: boolean;
}

interface PropertySchema {
  type?: string;
  title?: string;
  description?: string;
  unit?: string;
  default?: ParameterValue;
  minimum?: number;
  maximum?: number;
  exclusiveMinimum?: number;
  exclusiveMaximum?: number;
  enum?: string[];
}

/**
 * The pipeline stage each parameter belongs to, in the order the panel shows them.
 * `live`: the station applies a change by re-fusing its stored measurements. The delay
 * estimation's parameters are not live: a robot (or a bundle's import) computed each
 * measurement's evidence with them, and a re-fuse cannot compute it again.
 */
export const GROUPS: { title: string; live: boolean; names: string[] }[] = [
  {
    title: 'Detection',
    live: true,
    names: [
      'energy_threshold_dbfs',
      'peak_significance_min',
      'secondary_peak_ratio_min',
      'max_sources',
      'ego_poses_min',
      'ego_share_min',
      'ego_lag_tolerance_samples',
    ],
  },
  {
    title: 'Sensor model',
    live: true,
    names: [
      'sensor_model',
      'sector_width_rad',
      'focus_half_angle_rad',
      'lag_uncertainty_us',
      'microphone_height_m',
      'source_height_m',
      'reliable_range_m',
      'delta',
      'value_min',
      'value_max',
      'hit_probability',
      'miss_probability',
      'probability_min',
      'probability_max',
      'range_weight_ref_m',
      'soft_gain',
      'soft_zero',
    ],
  },
  { title: 'Grid', live: true, names: ['cell_m'] },
  {
    title: 'Candidates',
    live: true,
    names: [
      'touch_min',
      'require_triangulation',
      'hits_min',
      'triangulation_sector_gap',
      'candidate_confidence_min',
      'candidate_area_min_m2',
      'corroboration_share_min',
      'corroboration_significance_min',
      'merge_radius_m',
      'candidate_position',
    ],
  },
  {
    title: 'Delay estimation',
    live: false,
    names: [
      'band_low_hz',
      'band_high_hz',
      'weighting',
      'diffuse_field_weighting',
      'diffuse_field_subtraction',
      'tone_onsets',
      'phase_kernel_alpha',
      'phat_beta',
      'reverberation_time_s',
      'reverberation_level',
      'frame_s',
      'window_s',
      'upsampling',
    ],
  },
];

function groupOf(name: string): { title: string; live: boolean } {
  return GROUPS.find((g) => g.names.includes(name)) ?? { title: 'Other', live: true };
}

/** Every parameter of the schema, in panel order (unknown ones last, under "Other"). */
export function parameterFields(source: { properties: Record<string, PropertySchema> } = schema): ParameterField[] {
  const order = GROUPS.flatMap((g) => g.names);
  const rank = (name: string) => {
    const i = order.indexOf(name);
    return i < 0 ? order.length : i;
  };
  return Object.entries(source.properties)
    .map(([name, p]): ParameterField => {
      const kind =
        p.enum !== undefined ? 'choice' : p.type === 'boolean' ? 'switch' : p.type === 'integer' ? 'integer' : 'number';
      return {
        name,
        title: p.title ?? name,
        description: p.description ?? '',
        unit: p.unit ?? '',
        kind,
        default: p.default ?? (kind === 'switch' ? false : kind === 'choice' ? (p.enum?.[0] ?? '') : 0),
        minimum: p.minimum ?? p.exclusiveMinimum ?? null,
        maximum: p.maximum ?? p.exclusiveMaximum ?? null,
        exclusive: { minimum: p.exclusiveMinimum !== undefined, maximum: p.exclusiveMaximum !== undefined },
        choices: p.enum ?? [],
        group: groupOf(name).title,
        live: groupOf(name).live,
      };
    })
    .sort((a, b) => rank(a.name) - rank(b.name));
}

/** What the operator typed, checked against the field: the value, or why it is refused. */
export function parseParameter(field: ParameterField, text: string): { value: ParameterValue } | { error: string } {
  if (field.kind === 'switch') return { value: text === 'true' };
  if (field.kind === 'choice') {
    return field.choices.includes(text) ? { value: text } : { error: `choose one of ${field.choices.join(', ')}` };
  }
  const trimmed = text.trim();
  const value = Number(trimmed);
  if (trimmed === '' || !Number.isFinite(value)) return { error: 'enter a number' };
  if (field.kind === 'integer' && !Number.isInteger(value)) return { error: 'enter a whole number' };
  const { minimum, maximum, exclusive } = field;
  const unit = field.unit ? ` ${field.unit}` : '';
  if (minimum !== null && (exclusive.minimum ? value <= minimum : value < minimum)) {
    return { error: `must be ${exclusive.minimum ? 'above' : 'at least'} ${minimum}${unit}` };
  }
  if (maximum !== null && (exclusive.maximum ? value >= maximum : value > maximum)) {
    return { error: `must be ${exclusive.maximum ? 'below' : 'at most'} ${maximum}${unit}` };
  }
  return { value };
}

/** True when a value differs from the field's default (numbers compared to 1e-9 relative). */
export function differsFromDefault(field: ParameterField, value: unknown): boolean {
  if (typeof value === 'number' && typeof field.default === 'number') {
    return Math.abs(value - field.default) > 1e-9 * Math.max(1, Math.abs(field.default));
  }
  return value !== field.default;
}

/** A slider's step for a field: a hundredth of its range, or 1 for integers. */
export function sliderStep(field: ParameterField): number {
  if (field.kind === 'integer') return 1;
  if (field.minimum === null || field.maximum === null) return 0.01;
  const span = field.maximum - field.minimum;
  return Number((span / 200).toPrecision(1));
}

/** An angle in radians shown in degrees beside it (the operator thinks in degrees). */
export function degreesHint(field: ParameterField, value: unknown): string | null {
  return field.unit === 'rad' && typeof value === 'number' ? `${((value * 180) / Math.PI).toFixed(1)}°` : null;
}
