/** The stream's message types under their contract names (generated from shared-schema/). */
import type { components } from '../generated/messages';

type Schemas = components['schemas'];
export type StationMessage = Schemas['StationMessage'];
export type GridOut = Schemas['GridOut'];
export type LadarMapOut = Schemas['LadarMapOut'];
export type RaysMessage = Schemas['RaysMessage'];
