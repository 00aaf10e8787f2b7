/* Generated from shared-schema/ by scripts/generate-types.mjs: do not edit. */

export type paths = Record<string, never>;
export type webhooks = Record<string, never>;
export interface components {
    schemas: {
        /**
         * DecisionMessage
         * @description An operator's decision about a victim.
         */
        DecisionMessage: {
            /**
             * @description discriminator enum property added by openapi-typescript
             * @enum {string}
             */
            type: "decision";
            /** Victim Id */
            victim_id: number;
            /**
             * Kind
             * @description confirm, reject, undo (back to the status before the latest confirm or reject), note, signs_of_life, or manual_add (a victim the operator added by hand).
             * @enum {string}
             */
            kind: "confirm" | "reject" | "note" | "signs_of_life" | "manual_add" | "undo";
            /** Who */
            who: string;
            /**
             * Decided At
             * Format: date-time
             */
            decided_at: string;
            /** Payload */
            payload: {
                [key: string]: unknown;
            };
        };
        /**
         * ErrorMessage
         * @description Something the console asked for cannot be done; the connection may close after it.
         */
        ErrorMessage: {
            /**
             * @description discriminator enum property added by openapi-typescript
             * @enum {string}
             */
            type: "error";
            /** Detail */
            detail: string;
        };
        /**
         * FusionState
         * @description How far the map is: what it was fused with and how much of the log it holds.
         */
        FusionState: {
            /**
             * Measurements
             * @description Measurements in the session's log.
             */
            measurements: number;
            /**
             * Parameters Generation
             * @description Parameter, map or grid changes requested.
             */
            parameters_generation: number;
            /**
             * Fused Generation
             * @description The generation the map shows.
             */
            fused_generation: number;
            /**
             * Maps Fused
             * @description Maps fused from the whole log since the station started: the first, then one per re-fuse (a change of candidate parameters alone finds candidates on the same map).
             */
            maps_fused: number;
            /** Poses Fused */
            poses_fused: number;
            /** Readings Fused */
            readings_fused: number;
            /** Readings Ignored */
            readings_ignored: number;
            /** Readings Off Grid */
            readings_off_grid: number;
        };
        /**
         * GridOut
         * @description Where the sound grid lies: cell (row 0, col 0) has its lower-left corner at the origin.
         */
        GridOut: {
            /** Origin X M */
            origin_x_m: number;
            /** Origin Y M */
            origin_y_m: number;
            /** Cell M */
            cell_m: number;
            /**
             * Width
             * @description Columns (along x).
             */
            width: number;
            /**
             * Height
             * @description Rows (along y).
             */
            height: number;
        };
        /**
         * HelloMessage
         * @description The first message: the session, its parameters, the grid and the LADAR map.
         */
        HelloMessage: {
            /**
             * @description discriminator enum property added by openapi-typescript
             * @enum {string}
             */
            type: "hello";
            /**
             * Protocol
             * @default 1
             */
            protocol: number;
            session: components["schemas"]["SessionOut"];
            /** Parameters */
            parameters: {
                [key: string]: unknown;
            };
            grid: components["schemas"]["GridOut"];
            /**
             * Value Bounds
             * @description The sensor model's clamp of value.
             */
            value_bounds: [
                number,
                number
            ];
            map: components["schemas"]["LadarMapOut"] | null;
            /** Robots */
            robots: components["schemas"]["RobotOut"][];
            /**
             * Trails
             * @description Each robot's path so far, oldest first, thinned to steps of at least 5 cm and at most 2000 poses (station/trails.py); its last pose is the latest.
             */
            trails: {
                [key: string]: components["schemas"]["PoseOut"][];
            };
        };
        /**
         * LadarMapOut
         * @description The session's LADAR map: its YAML, where its image is, and its extent.
         */
        LadarMapOut: {
            /** Yaml Text */
            yaml_text: string;
            /** Image Name */
            image_name: string;
            /** Image Url */
            image_url: string;
            /**
             * Loaded At
             * Format: date-time
             */
            loaded_at: string;
            /** Resolution M */
            resolution_m: number;
            /** Origin M */
            origin_m: [
                number,
                number,
                number
            ];
            /** Width */
            width: number;
            /** Height */
            height: number;
        };
        /**
         * MapMessage
         * @description A LADAR map was loaded; a snapshot on its grid follows.
         */
        MapMessage: {
            /**
             * @description discriminator enum property added by openapi-typescript
             * @enum {string}
             */
            type: "map";
            map: components["schemas"]["LadarMapOut"];
        };
        /**
         * ParametersMessage
         * @description The operator changed the parameters; a snapshot fused with them follows.
         */
        ParametersMessage: {
            /**
             * @description discriminator enum property added by openapi-typescript
             * @enum {string}
             */
            type: "parameters";
            /** Parameters */
            parameters: {
                [key: string]: unknown;
            };
            /**
             * Changed At
             * Format: date-time
             */
            changed_at: string;
            /** Who */
            who: string;
            /** Generation */
            generation: number;
        };
        /**
         * PoseOut
         * @description The latest pose the station has of a robot.
         */
        PoseOut: {
            /** T S */
            t_s: number;
            /** X M */
            x_m: number;
            /** Y M */
            y_m: number;
            /** Yaw Rad */
            yaw_rad: number;
        };
        /**
         * RaysMessage
         * @description A robot's latest bearings, map frame: each peak is a zone of two directions.
         */
        RaysMessage: {
            /**
             * @description discriminator enum property added by openapi-typescript
             * @enum {string}
             */
            type: "rays";
            /** Robot */
            robot: string;
            /** T S */
            t_s: number;
            /** X M */
            x_m: number;
            /** Y M */
            y_m: number;
            /** Directions Rad */
            directions_rad: [
                number,
                number
            ][];
        };
        /**
         * RobotMessage
         * @description A robot's latest pose and batch counts.
         */
        RobotMessage: {
            /**
             * @description discriminator enum property added by openapi-typescript
             * @enum {string}
             */
            type: "robot";
            robot: components["schemas"]["RobotOut"];
        };
        /**
         * RobotOut
         * @description A robot of a session and what its batches tell.
         */
        RobotOut: {
            /** Robot */
            robot: string;
            /** Mics M */
            mics_m: [
                [
                    number,
                    number
                ],
                [
                    number,
                    number
                ]
            ];
            /** Last Seen At */
            last_seen_at: string | null;
            /**
             * Batches
             * @description Batches received (a resend counts once), the waiting ones included.
             */
            batches: number;
            /**
             * Missing Batches
             * @description Numbers below the highest received never seen.
             */
            missing_batches: number;
            /**
             * Waiting Batches
             * @description Observation batches kept in the store waiting for their poses.
             */
            waiting_batches: number;
            last_pose: components["schemas"]["PoseOut"] | null;
        };
        /**
         * SessionOut
         * @description A session as the station shows it.
         */
        SessionOut: {
            /** Id */
            id: number;
            /** Name */
            name: string;
            /**
             * Created At
             * Format: date-time
             */
            created_at: string;
            settings: components["schemas"]["SessionSettings"];
            grid: components["schemas"]["GridOut"];
            fusion: components["schemas"]["FusionState"];
        };
        /**
         * SessionSettings
         * @description What a session says about its mission: the victim sheet's header, the LADAR map's source.
         */
        SessionSettings: {
            /**
             * Team
             * @description Team name, as the RoboCup pois sheet writes it.
             * @default
             */
            team: string;
            /**
             * Country
             * @description The team's country, as the pois sheet writes it.
             * @default
             */
            country: string;
            /**
             * Mission
             * @description Mission (run) name, as the pois sheet writes it.
             * @default
             */
            mission: string;
            /**
             * Ladar Map
             * @description Where the LADAR map came from (a map.yaml name or path), if any.
             * @default null
             */
            ladar_map: string | null;
        };
        /**
         * SignsOfLife
         * @description What shows the victim is alive: true, false, or null for not assessed.
         */
        SignsOfLife: {
            /**
             * Sound
             * @default null
             */
            sound: boolean | null;
            /**
             * Visual
             * @default null
             */
            visual: boolean | null;
            /**
             * Heat
             * @default null
             */
            heat: boolean | null;
            /**
             * Co2
             * @default null
             */
            co2: boolean | null;
            /**
             * Motion
             * @default null
             */
            motion: boolean | null;
        } & {
            [key: string]: unknown;
        };
        /**
         * SnapshotMessage
         * @description A full snapshot follows: `frames` binary snapshot bands, all with sequence `seq`.
         */
        SnapshotMessage: {
            /**
             * @description discriminator enum property added by openapi-typescript
             * @enum {string}
             */
            type: "snapshot";
            /** Seq */
            seq: number;
            /** Frames */
            frames: number;
            grid: components["schemas"]["GridOut"];
            /**
             * Parameters
             * @description The parameters this map was fused with.
             */
            parameters: {
                [key: string]: unknown;
            };
            /** Value Bounds */
            value_bounds: [
                number,
                number
            ];
            /** Victims */
            victims: components["schemas"]["Victim"][];
        };
        /**
         * Victim
         * @description One victim or candidate, in the map frame.
         */
        Victim: {
            /**
             * Id
             * @description Stable for the life of the session; the same on every export.
             */
            id: number;
            /**
             * Status
             * @description candidate (found by the map), confirmed or rejected.
             * @enum {string}
             */
            status: "candidate" | "confirmed" | "rejected";
            /**
             * X M
             * @description Estimated position, map frame, m.
             */
            x_m: number;
            /**
             * Y M
             * @description Estimated position, map frame, m.
             */
            y_m: number;
            /**
             * Confidence
             * @description Confidence that a source is there.
             */
            confidence: number;
            /**
             * Covariance M2
             * @description 2×2 covariance of the position, m².
             */
            covariance_m2: [
                [
                    number,
                    number
                ],
                [
                    number,
                    number
                ]
            ];
            /**
             * Area M2
             * @description Area of the candidate region, m².
             */
            area_m2: number;
            /**
             * Observations
             * @description Readings whose detected zone holds the position.
             */
            observations: number;
            /**
             * Robots
             * @description Robots that heard it.
             */
            robots: string[];
            /**
             * First Heard S
             * @description Robot-clock time first heard, s.
             */
            first_heard_s: number | null;
            /**
             * Last Heard S
             * @description Robot-clock time last heard, s.
             */
            last_heard_s: number | null;
            signs_of_life: components["schemas"]["SignsOfLife"];
            /**
             * Notes
             * @default
             */
            notes: string;
        } & {
            [key: string]: unknown;
        };
        /**
         * VictimsMessage
         * @description The victims changed: all of them, as GET /victims has them.
         */
        VictimsMessage: {
            /**
             * @description discriminator enum property added by openapi-typescript
             * @enum {string}
             */
            type: "victims";
            /** Victims */
            victims: components["schemas"]["Victim"][];
        };
        /** @description Any JSON message the station sends on `WS /ws/sessions/{sid}` (by its `type`). */
        StationMessage: components["schemas"]["HelloMessage"] | components["schemas"]["SnapshotMessage"] | components["schemas"]["RobotMessage"] | components["schemas"]["RaysMessage"] | components["schemas"]["VictimsMessage"] | components["schemas"]["ParametersMessage"] | components["schemas"]["DecisionMessage"] | components["schemas"]["MapMessage"] | components["schemas"]["ErrorMessage"];
    };
    responses: never;
    parameters: never;
    requestBodies: never;
    headers: never;
    pathItems: never;
}
export type SchemaDecisionMessage = components['schemas']['DecisionMessage'];
export type SchemaErrorMessage = components['schemas']['ErrorMessage'];
export type SchemaFusionState = components['schemas']['FusionState'];
export type SchemaGridOut = components['schemas']['GridOut'];
export type SchemaHelloMessage = components['schemas']['HelloMessage'];
export type SchemaLadarMapOut = components['schemas']['LadarMapOut'];
export type SchemaMapMessage = components['schemas']['MapMessage'];
export type SchemaParametersMessage = components['schemas']['ParametersMessage'];
export type SchemaPoseOut = components['schemas']['PoseOut'];
export type SchemaRaysMessage = components['schemas']['RaysMessage'];
export type SchemaRobotMessage = components['schemas']['RobotMessage'];
export type SchemaRobotOut = components['schemas']['RobotOut'];
export type SchemaSessionOut = components['schemas']['SessionOut'];
export type SchemaSessionSettings = components['schemas']['SessionSettings'];
export type SchemaSignsOfLife = components['schemas']['SignsOfLife'];
export type SchemaSnapshotMessage = components['schemas']['SnapshotMessage'];
export type SchemaVictim = components['schemas']['Victim'];
export type SchemaVictimsMessage = components['schemas']['VictimsMessage'];
export type SchemaStationMessage = components['schemas']['StationMessage'];
export type $defs = Record<string, never>;
export type operations = Record<string, never>;
