/* Generated from shared-schema/ by scripts/generate-types.mjs: do not edit. */

export interface paths {
    "/api/health": {
        parameters: {
            query?: never;
            header?: never;
            path?: never;
            cookie?: never;
        };
        /**
         * Health
         * @description The station answers; how many sessions it holds.
         */
        get: operations["health_api_health_get"];
        put?: never;
        post?: never;
        delete?: never;
        options?: never;
        head?: never;
        patch?: never;
        trace?: never;
    };
    "/api/sessions": {
        parameters: {
            query?: never;
            header?: never;
            path?: never;
            cookie?: never;
        };
        /**
         * List Sessions
         * @description Every session, oldest first.
         */
        get: operations["list_sessions_api_sessions_get"];
        put?: never;
        /**
         * Create Session
         * @description A new session; its `id` is what every other route takes.
         */
        post: operations["create_session_api_sessions_post"];
        delete?: never;
        options?: never;
        head?: never;
        patch?: never;
        trace?: never;
    };
    "/api/sessions/import": {
        parameters: {
            query?: never;
            header?: never;
            path?: never;
            cookie?: never;
        };
        get?: never;
        put?: never;
        /**
         * Import Session
         * @description Replay a session bundle into a new session (its audio archived); the new session.
         *
         *     With it, what the bundle's recordings say is wrong with a robot's microphones.
         */
        post: operations["import_session_api_sessions_import_post"];
        delete?: never;
        options?: never;
        head?: never;
        patch?: never;
        trace?: never;
    };
    "/api/sessions/{sid}": {
        parameters: {
            query?: never;
            header?: never;
            path?: never;
            cookie?: never;
        };
        /**
         * Get Session
         * @description One session, its grid and how far its map is fused.
         */
        get: operations["get_session_api_sessions__sid__get"];
        put?: never;
        post?: never;
        delete?: never;
        options?: never;
        head?: never;
        patch?: never;
        trace?: never;
    };
    "/api/sessions/{sid}/export/bundle.zip": {
        parameters: {
            query?: never;
            header?: never;
            path?: never;
            cookie?: never;
        };
        /**
         * Bundle Zip
         * @description The session as a session bundle, with its archived audio (`earshot replay` reads it).
         */
        get: operations["bundle_zip_api_sessions__sid__export_bundle_zip_get"];
        put?: never;
        post?: never;
        delete?: never;
        options?: never;
        head?: never;
        patch?: never;
        trace?: never;
    };
    "/api/sessions/{sid}/export/map.tfw": {
        parameters: {
            query?: never;
            header?: never;
            path?: never;
            cookie?: never;
        };
        /**
         * Map Tfw
         * @description The ESRI world file that places map.tif in the map frame.
         */
        get: operations["map_tfw_api_sessions__sid__export_map_tfw_get"];
        put?: never;
        post?: never;
        delete?: never;
        options?: never;
        head?: never;
        patch?: never;
        trace?: never;
    };
    "/api/sessions/{sid}/export/map.tif": {
        parameters: {
            query?: never;
            header?: never;
            path?: never;
            cookie?: never;
        };
        /**
         * Map Tif
         * @description The map image with the victims as numbered red circles (hector_geotiff's style).
         */
        get: operations["map_tif_api_sessions__sid__export_map_tif_get"];
        put?: never;
        post?: never;
        delete?: never;
        options?: never;
        head?: never;
        patch?: never;
        trace?: never;
    };
    "/api/sessions/{sid}/export/pois.csv": {
        parameters: {
            query?: never;
            header?: never;
            path?: never;
            cookie?: never;
        };
        /**
         * Pois Csv
         * @description The RoboCup pois sheet 1.2.
         */
        get: operations["pois_csv_api_sessions__sid__export_pois_csv_get"];
        put?: never;
        post?: never;
        delete?: never;
        options?: never;
        head?: never;
        patch?: never;
        trace?: never;
    };
    "/api/sessions/{sid}/export/sheet.pdf": {
        parameters: {
            query?: never;
            header?: never;
            path?: never;
            cookie?: never;
        };
        /**
         * Sheet Pdf
         * @description The printable victim sheet: the map with numbered victims, then their table.
         */
        get: operations["sheet_pdf_api_sessions__sid__export_sheet_pdf_get"];
        put?: never;
        post?: never;
        delete?: never;
        options?: never;
        head?: never;
        patch?: never;
        trace?: never;
    };
    "/api/sessions/{sid}/export/victims.json": {
        parameters: {
            query?: never;
            header?: never;
            path?: never;
            cookie?: never;
        };
        /**
         * Victims Json
         * @description The victims as earshot-victims/1, with every parameter the map was made with.
         */
        get: operations["victims_json_api_sessions__sid__export_victims_json_get"];
        put?: never;
        post?: never;
        delete?: never;
        options?: never;
        head?: never;
        patch?: never;
        trace?: never;
    };
    "/api/sessions/{sid}/map": {
        parameters: {
            query?: never;
            header?: never;
            path?: never;
            cookie?: never;
        };
        /**
         * Get Map
         * @description The LADAR map's YAML, extent and where to fetch its image.
         */
        get: operations["get_map_api_sessions__sid__map_get"];
        /**
         * Put Map
         * @description Load the session's LADAR map; the sound grid moves onto its extent (a re-fuse).
         */
        put: operations["put_map_api_sessions__sid__map_put"];
        post?: never;
        delete?: never;
        options?: never;
        head?: never;
        patch?: never;
        trace?: never;
    };
    "/api/sessions/{sid}/map/image": {
        parameters: {
            query?: never;
            header?: never;
            path?: never;
            cookie?: never;
        };
        /**
         * Get Map Image
         * @description The LADAR map's PGM image, as loaded.
         */
        get: operations["get_map_image_api_sessions__sid__map_image_get"];
        put?: never;
        post?: never;
        delete?: never;
        options?: never;
        head?: never;
        patch?: never;
        trace?: never;
    };
    "/api/sessions/{sid}/params": {
        parameters: {
            query?: never;
            header?: never;
            path?: never;
            cookie?: never;
        };
        /**
         * Get Parameters
         * @description The session's parameters (every one), and who set them when.
         */
        get: operations["get_parameters_api_sessions__sid__params_get"];
        put?: never;
        post?: never;
        delete?: never;
        options?: never;
        head?: never;
        /**
         * Patch Parameters
         * @description Change some parameters; the map is re-fused with them and a snapshot pushed.
         */
        patch: operations["patch_parameters_api_sessions__sid__params_patch"];
        trace?: never;
    };
    "/api/sessions/{sid}/robots": {
        parameters: {
            query?: never;
            header?: never;
            path?: never;
            cookie?: never;
        };
        /**
         * List Robots
         * @description Every robot: batches received, missing numbers, waiting batches, latest pose.
         */
        get: operations["list_robots_api_sessions__sid__robots_get"];
        put?: never;
        post?: never;
        delete?: never;
        options?: never;
        head?: never;
        patch?: never;
        trace?: never;
    };
    "/api/sessions/{sid}/robots/{rid}": {
        parameters: {
            query?: never;
            header?: never;
            path?: never;
            cookie?: never;
        };
        get?: never;
        /**
         * Register Robot
         * @description Register a robot with its microphones (again with the same ones changes nothing).
         */
        put: operations["register_robot_api_sessions__sid__robots__rid__put"];
        post?: never;
        delete?: never;
        options?: never;
        head?: never;
        patch?: never;
        trace?: never;
    };
    "/api/sessions/{sid}/robots/{rid}/observations": {
        parameters: {
            query?: never;
            header?: never;
            path?: never;
            cookie?: never;
        };
        get?: never;
        put?: never;
        /**
         * Add Observations
         * @description A batch of observations, joined with the robot's poses into stored measurements.
         *
         *     202 with `waiting: true` when the robot's poses do not reach the batch yet: it is kept
         *     in the store (`stored: true`, the robot may drop it) and becomes measurements when a
         *     pose batch reaches its last window.
         */
        post: operations["add_observations_api_sessions__sid__robots__rid__observations_post"];
        delete?: never;
        options?: never;
        head?: never;
        patch?: never;
        trace?: never;
    };
    "/api/sessions/{sid}/robots/{rid}/poses": {
        parameters: {
            query?: never;
            header?: never;
            path?: never;
            cookie?: never;
        };
        get?: never;
        put?: never;
        /**
         * Add Poses
         * @description A batch of poses (robot clock, map frame); a resent batch is answered `duplicate`.
         */
        post: operations["add_poses_api_sessions__sid__robots__rid__poses_post"];
        delete?: never;
        options?: never;
        head?: never;
        patch?: never;
        trace?: never;
    };
    "/api/sessions/{sid}/victims": {
        parameters: {
            query?: never;
            header?: never;
            path?: never;
            cookie?: never;
        };
        /**
         * List Victims
         * @description Every victim and candidate, by id, shaped as in the victim export.
         */
        get: operations["list_victims_api_sessions__sid__victims_get"];
        put?: never;
        /**
         * Add Victim
         * @description Add a victim the operator saw at a place on the map: confirmed, with a new id.
         *
         *     A candidate region within the merge radius is matched to it, as to any judged victim;
         *     a place off the session's grid is refused (422, saying where the grid is).
         */
        post: operations["add_victim_api_sessions__sid__victims_post"];
        delete?: never;
        options?: never;
        head?: never;
        patch?: never;
        trace?: never;
    };
    "/api/sessions/{sid}/victims/{vid}": {
        parameters: {
            query?: never;
            header?: never;
            path?: never;
            cookie?: never;
        };
        get?: never;
        put?: never;
        post?: never;
        delete?: never;
        options?: never;
        head?: never;
        /**
         * Patch Victim
         * @description Set a victim's notes and signs of life (absent fields stay as they are).
         */
        patch: operations["patch_victim_api_sessions__sid__victims__vid__patch"];
        trace?: never;
    };
    "/api/sessions/{sid}/victims/{vid}/confirm": {
        parameters: {
            query?: never;
            header?: never;
            path?: never;
            cookie?: never;
        };
        get?: never;
        put?: never;
        /**
         * Confirm
         * @description Confirm a victim: it stays confirmed through re-fuses and absorbs near candidates.
         */
        post: operations["confirm_api_sessions__sid__victims__vid__confirm_post"];
        delete?: never;
        options?: never;
        head?: never;
        patch?: never;
        trace?: never;
    };
    "/api/sessions/{sid}/victims/{vid}/reject": {
        parameters: {
            query?: never;
            header?: never;
            path?: never;
            cookie?: never;
        };
        get?: never;
        put?: never;
        /**
         * Reject
         * @description Reject a candidate: it stays rejected (and off the exported sheets).
         */
        post: operations["reject_api_sessions__sid__victims__vid__reject_post"];
        delete?: never;
        options?: never;
        head?: never;
        patch?: never;
        trace?: never;
    };
    "/api/sessions/{sid}/victims/{vid}/undo": {
        parameters: {
            query?: never;
            header?: never;
            path?: never;
            cookie?: never;
        };
        get?: never;
        put?: never;
        /**
         * Undo
         * @description Undo the victim's latest confirm or reject: it gets back the status it had before.
         *
         *     Each undo goes one decision further back; with none left to undo: 409.
         */
        post: operations["undo_api_sessions__sid__victims__vid__undo_post"];
        delete?: never;
        options?: never;
        head?: never;
        patch?: never;
        trace?: never;
    };
}
export type webhooks = Record<string, never>;
export interface components {
    schemas: {
        /**
         * BatchReceipt
         * @description What became of a batch: stored (as measurements, or waiting for poses), or a resend.
         *
         *     An observation batch its robot's poses do not reach yet is answered 202 with `waiting`:
         *     it is kept in the store as it came and becomes measurements when a pose batch reaches
         *     its last window (that pose batch's receipt counts it in `released`).
         */
        BatchReceipt: {
            /**
             * Duplicate
             * @description This batch number was received before: nothing new was stored.
             */
            duplicate: boolean;
            /**
             * Measurements
             * @description Measurements stored from this batch.
             * @default 0
             */
            measurements: number;
            /**
             * Released
             * @description Waiting observation batches this pose batch released.
             * @default 0
             */
            released: number;
            /** Seq */
            seq: number;
            /**
             * Stored
             * @description The batch is in the store, safe from a station restart (a robot may drop it from its resend buffer): as measurements or, with `waiting`, as observations kept for their poses. True on every answer of this station; earlier stations kept waiting batches in memory only and answered false (keep and resend).
             */
            stored: boolean;
            /**
             * Unposed
             * @description Observations dropped: before the robot's first pose.
             * @default 0
             */
            unposed: number;
            /**
             * Waiting
             * @description An observation batch kept in the store until its robot's poses reach its last window; its measurements are made, stored and fused then.
             * @default false
             */
            waiting: boolean;
        };
        /** Body_import_session_api_sessions_import_post */
        Body_import_session_api_sessions_import_post: {
            /**
             * File
             * Format: binary
             * @description A session bundle, .zip or .tar.gz.
             */
            file: string;
        };
        /** Body_put_map_api_sessions__sid__map_put */
        Body_put_map_api_sessions__sid__map_put: {
            /**
             * Image
             * Format: binary
             * @description The PGM image its `image` key names.
             */
            image: string;
            /**
             * Yaml
             * Format: binary
             * @description The map_server YAML file.
             */
            yaml: string;
        };
        /**
         * FusionState
         * @description How far the map is: what it was fused with and how much of the log it holds.
         */
        FusionState: {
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
            /** Cell M */
            cell_m: number;
            /**
             * Height
             * @description Rows (along y).
             */
            height: number;
            /** Origin X M */
            origin_x_m: number;
            /** Origin Y M */
            origin_y_m: number;
            /**
             * Width
             * @description Columns (along x).
             */
            width: number;
        };
        /** HTTPValidationError */
        HTTPValidationError: {
            /** Detail */
            detail?: components["schemas"]["ValidationError"][];
        };
        /**
         * Health
         * @description The station answers.
         */
        Health: {
            /** Sessions */
            sessions: number;
            /**
             * Status
             * @default ok
             * @constant
             */
            status: "ok";
            /** Store Schema Version */
            store_schema_version: number;
        };
        /**
         * ImportedSession
         * @description A session a bundle was imported into, and what its recordings say is miswired.
         */
        ImportedSession: {
            /**
             * Created At
             * Format: date-time
             */
            created_at: string;
            fusion: components["schemas"]["FusionState"];
            grid: components["schemas"]["GridOut"];
            /** Id */
            id: number;
            /** Name */
            name: string;
            settings: components["schemas"]["SessionSettings"];
            /**
             * Warnings
             * @description One line per robot whose microphones look inverted and per recording with a silent or much quieter channel (see `earshot.wiring_check`); empty when the recordings look wired right. The session is imported either way.
             */
            warnings: string[];
        };
        /**
         * LadarMapOut
         * @description The session's LADAR map: its YAML, where its image is, and its extent.
         */
        LadarMapOut: {
            /** Height */
            height: number;
            /** Image Name */
            image_name: string;
            /** Image Url */
            image_url: string;
            /**
             * Loaded At
             * Format: date-time
             */
            loaded_at: string;
            /** Origin M */
            origin_m: [
                number,
                number,
                number
            ];
            /** Resolution M */
            resolution_m: number;
            /** Width */
            width: number;
            /** Yaml Text */
            yaml_text: string;
        };
        /**
         * ObservationBatch
         * @description A batch of a robot's observations, with the rate their lags count at and c.
         */
        ObservationBatch: {
            /** Observations */
            observations: components["schemas"]["ObservationIn"][];
            /**
             * Sample Rate Hz
             * @description The rate the observations' lags are counted at: Earshot's estimator counts them at 48 kHz at least, whatever the audio's rate (`lag_rate_hz`).
             */
            sample_rate_hz: number;
            /**
             * Seq
             * @description Per-robot batch number, 0, 1, 2, …
             */
            seq: number;
            /**
             * Speed Of Sound M S
             * @default 343
             */
            speed_of_sound_m_s: number;
        };
        /**
         * ObservationIn
         * @description What one analysis window said (`earshot.dsp.estimator.Observation`).
         */
        ObservationIn: {
            /**
             * Duration S
             * @description Length of the audio it came from, s.
             * @default 0
             */
            duration_s: number;
            /**
             * Energy Dbfs
             * @description Band energy, dBFS.
             */
            energy_dbfs: number;
            /**
             * Evidence
             * @description Normalised correlation at lags -K … K.
             */
            evidence: number[];
            /**
             * Noise Deviation
             * @description Its deviation under pure noise.
             */
            noise_deviation: number;
            /** Peaks */
            peaks?: components["schemas"]["PeakIn"][];
            /**
             * T S
             * @description Robot-clock time of the window's middle, s.
             */
            t_s: number;
        };
        /**
         * ParametersOut
         * @description The session's parameters (the last change) and who changed them when.
         */
        ParametersOut: {
            /** Changed At */
            changed_at: string | null;
            /** Generation */
            generation: number;
            /** Parameters */
            parameters: {
                [key: string]: unknown;
            };
            /** Who */
            who: string | null;
        };
        /**
         * PeakIn
         * @description A detected source: its lag (samples, mic 1 after mic 0) and its correlation score.
         */
        PeakIn: {
            /** Lag Samples */
            lag_samples: number;
            /** Score */
            score: number;
        };
        /**
         * PoseBatch
         * @description A batch of a robot's poses, times non-decreasing.
         */
        PoseBatch: {
            /** Poses */
            poses: components["schemas"]["PoseIn"][];
            /**
             * Seq
             * @description Per-robot batch number, 0, 1, 2, …
             */
            seq: number;
        };
        /**
         * PoseIn
         * @description A robot pose at a robot-clock time, map frame.
         */
        PoseIn: {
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
         * RobotList
         * @description The robots of a session, in registration order.
         */
        RobotList: {
            /** Robots */
            robots: components["schemas"]["RobotOut"][];
        };
        /**
         * RobotOut
         * @description A robot of a session and what its batches tell.
         */
        RobotOut: {
            /**
             * Batches
             * @description Batches received (a resend counts once), the waiting ones included.
             */
            batches: number;
            last_pose: components["schemas"]["PoseOut"] | null;
            /** Last Seen At */
            last_seen_at: string | null;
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
            /**
             * Missing Batches
             * @description Numbers below the highest received never seen.
             */
            missing_batches: number;
            /** Robot */
            robot: string;
            /**
             * Waiting Batches
             * @description Observation batches kept in the store waiting for their poses.
             */
            waiting_batches: number;
        };
        /**
         * RobotRegistration
         * @description A robot joins a session with its microphone pair's positions (robot frame, m).
         */
        RobotRegistration: {
            /**
             * Mics M
             * @description Microphone 0 and microphone 1, (x, y) in the robot frame, m.
             */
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
        };
        /**
         * SessionCreate
         * @description A new session: its name and its mission settings (team, country, mission).
         */
        SessionCreate: {
            /**
             * Name
             * @description Session name.
             */
            name: string;
            settings?: components["schemas"]["SessionSettings"];
        };
        /**
         * SessionList
         * @description Every session, oldest first.
         */
        SessionList: {
            /** Sessions */
            sessions: components["schemas"]["SessionOut"][];
        };
        /**
         * SessionOut
         * @description A session as the station shows it.
         */
        SessionOut: {
            /**
             * Created At
             * Format: date-time
             */
            created_at: string;
            fusion: components["schemas"]["FusionState"];
            grid: components["schemas"]["GridOut"];
            /** Id */
            id: number;
            /** Name */
            name: string;
            settings: components["schemas"]["SessionSettings"];
        };
        /**
         * SessionSettings
         * @description What a session says about its mission: the victim sheet's header, the LADAR map's source.
         */
        SessionSettings: {
            /**
             * Country
             * @description The team's country, as the pois sheet writes it.
             * @default
             */
            country: string;
            /**
             * Ladar Map
             * @description Where the LADAR map came from (a map.yaml name or path), if any.
             */
            ladar_map?: string | null;
            /**
             * Mission
             * @description Mission (run) name, as the pois sheet writes it.
             * @default
             */
            mission: string;
            /**
             * Team
             * @description Team name, as the RoboCup pois sheet writes it.
             * @default
             */
            team: string;
        };
        /**
         * SignsOfLife
         * @description What shows the victim is alive: true, false, or null for not assessed.
         */
        SignsOfLife: {
            /** Co2 */
            co2: boolean | null;
            /** Heat */
            heat: boolean | null;
            /** Motion */
            motion: boolean | null;
            /** Sound */
            sound: boolean | null;
            /** Visual */
            visual: boolean | null;
        } & {
            [key: string]: unknown;
        };
        /**
         * SignsOfLifePatch
         * @description Signs of life to set: true, false, or null for not assessed; absent ones are kept.
         */
        SignsOfLifePatch: {
            /** Co2 */
            co2?: boolean | null;
            /** Heat */
            heat?: boolean | null;
            /** Motion */
            motion?: boolean | null;
            /** Sound */
            sound?: boolean | null;
            /** Visual */
            visual?: boolean | null;
        };
        /** ValidationError */
        ValidationError: {
            /** Context */
            ctx?: Record<string, never>;
            /** Input */
            input?: unknown;
            /** Location */
            loc: (string | number)[];
            /** Message */
            msg: string;
            /** Error Type */
            type: string;
        };
        /**
         * Victim
         * @description One victim or candidate, in the map frame.
         */
        Victim: {
            /**
             * Area M2
             * @description Area of the candidate region, m².
             */
            area_m2: number;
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
             * First Heard S
             * @description Robot-clock time first heard, s.
             */
            first_heard_s: number | null;
            /**
             * Id
             * @description Stable for the life of the session; the same on every export.
             */
            id: number;
            /**
             * Last Heard S
             * @description Robot-clock time last heard, s.
             */
            last_heard_s: number | null;
            /**
             * Notes
             * @default
             */
            notes: string;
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
            signs_of_life: components["schemas"]["SignsOfLife"];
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
        } & {
            [key: string]: unknown;
        };
        /**
         * VictimCreate
         * @description A victim the operator saw (on camera, on site) at a place on the map: added confirmed.
         */
        VictimCreate: {
            /**
             * Notes
             * @description What the operator saw.
             * @default
             */
            notes: string;
            /**
             * X M
             * @description Where, map frame, m: inside the session's grid.
             */
            x_m: number;
            /**
             * Y M
             * @description Where, map frame, m: inside the session's grid.
             */
            y_m: number;
        };
        /**
         * VictimList
         * @description The session's victims, shaped as in the victim export.
         */
        VictimList: {
            /** Victims */
            victims: components["schemas"]["Victim"][];
        };
        /**
         * VictimPatch
         * @description Notes and signs of life of a victim; absent fields are left as they are.
         */
        VictimPatch: {
            /** Notes */
            notes?: string | null;
            signs_of_life?: components["schemas"]["SignsOfLifePatch"] | null;
        };
    };
    responses: never;
    parameters: never;
    requestBodies: never;
    headers: never;
    pathItems: never;
}
export type $defs = Record<string, never>;
export interface operations {
    health_api_health_get: {
        parameters: {
            query?: never;
            header?: never;
            path?: never;
            cookie?: never;
        };
        requestBody?: never;
        responses: {
            /** @description Successful Response */
            200: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["Health"];
                };
            };
        };
    };
    list_sessions_api_sessions_get: {
        parameters: {
            query?: never;
            header?: never;
            path?: never;
            cookie?: never;
        };
        requestBody?: never;
        responses: {
            /** @description Successful Response */
            200: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["SessionList"];
                };
            };
        };
    };
    create_session_api_sessions_post: {
        parameters: {
            query?: never;
            header?: never;
            path?: never;
            cookie?: never;
        };
        requestBody: {
            content: {
                "application/json": components["schemas"]["SessionCreate"];
            };
        };
        responses: {
            /** @description Successful Response */
            201: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["SessionOut"];
                };
            };
            /** @description Validation Error */
            422: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["HTTPValidationError"];
                };
            };
        };
    };
    import_session_api_sessions_import_post: {
        parameters: {
            query?: never;
            header?: never;
            path?: never;
            cookie?: never;
        };
        requestBody: {
            content: {
                "multipart/form-data": components["schemas"]["Body_import_session_api_sessions_import_post"];
            };
        };
        responses: {
            /** @description Successful Response */
            201: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["ImportedSession"];
                };
            };
            /** @description Not a .zip or .tar.gz, or a member outside the bundle. */
            400: {
                headers: {
                    [name: string]: unknown;
                };
                content?: never;
            };
            /** @description The upload is over the station's limit (`earshot serve --max-upload-mib`, 512 MiB by default), or what it unpacks to over twice that. */
            413: {
                headers: {
                    [name: string]: unknown;
                };
                content?: never;
            };
            /** @description The bundle cannot be read (the message names the file). */
            422: {
                headers: {
                    [name: string]: unknown;
                };
                content?: never;
            };
        };
    };
    get_session_api_sessions__sid__get: {
        parameters: {
            query?: never;
            header?: never;
            path: {
                sid: number;
            };
            cookie?: never;
        };
        requestBody?: never;
        responses: {
            /** @description Successful Response */
            200: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["SessionOut"];
                };
            };
            /** @description Validation Error */
            422: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["HTTPValidationError"];
                };
            };
        };
    };
    bundle_zip_api_sessions__sid__export_bundle_zip_get: {
        parameters: {
            query?: never;
            header?: never;
            path: {
                sid: number;
            };
            cookie?: never;
        };
        requestBody?: never;
        responses: {
            /** @description Successful Response */
            200: {
                headers: {
                    [name: string]: unknown;
                };
                content?: never;
            };
            /** @description Validation Error */
            422: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["HTTPValidationError"];
                };
            };
        };
    };
    map_tfw_api_sessions__sid__export_map_tfw_get: {
        parameters: {
            query?: never;
            header?: never;
            path: {
                sid: number;
            };
            cookie?: never;
        };
        requestBody?: never;
        responses: {
            /** @description Successful Response */
            200: {
                headers: {
                    [name: string]: unknown;
                };
                content?: never;
            };
            /** @description Validation Error */
            422: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["HTTPValidationError"];
                };
            };
        };
    };
    map_tif_api_sessions__sid__export_map_tif_get: {
        parameters: {
            query?: never;
            header?: never;
            path: {
                sid: number;
            };
            cookie?: never;
        };
        requestBody?: never;
        responses: {
            /** @description Successful Response */
            200: {
                headers: {
                    [name: string]: unknown;
                };
                content?: never;
            };
            /** @description Validation Error */
            422: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["HTTPValidationError"];
                };
            };
        };
    };
    pois_csv_api_sessions__sid__export_pois_csv_get: {
        parameters: {
            query?: never;
            header?: never;
            path: {
                sid: number;
            };
            cookie?: never;
        };
        requestBody?: never;
        responses: {
            /** @description Successful Response */
            200: {
                headers: {
                    [name: string]: unknown;
                };
                content?: never;
            };
            /** @description Validation Error */
            422: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["HTTPValidationError"];
                };
            };
        };
    };
    sheet_pdf_api_sessions__sid__export_sheet_pdf_get: {
        parameters: {
            query?: never;
            header?: never;
            path: {
                sid: number;
            };
            cookie?: never;
        };
        requestBody?: never;
        responses: {
            /** @description Successful Response */
            200: {
                headers: {
                    [name: string]: unknown;
                };
                content?: never;
            };
            /** @description Validation Error */
            422: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["HTTPValidationError"];
                };
            };
        };
    };
    victims_json_api_sessions__sid__export_victims_json_get: {
        parameters: {
            query?: never;
            header?: never;
            path: {
                sid: number;
            };
            cookie?: never;
        };
        requestBody?: never;
        responses: {
            /** @description Successful Response */
            200: {
                headers: {
                    [name: string]: unknown;
                };
                content?: never;
            };
            /** @description Validation Error */
            422: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["HTTPValidationError"];
                };
            };
        };
    };
    get_map_api_sessions__sid__map_get: {
        parameters: {
            query?: never;
            header?: never;
            path: {
                sid: number;
            };
            cookie?: never;
        };
        requestBody?: never;
        responses: {
            /** @description Successful Response */
            200: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["LadarMapOut"];
                };
            };
            /** @description Validation Error */
            422: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["HTTPValidationError"];
                };
            };
        };
    };
    put_map_api_sessions__sid__map_put: {
        parameters: {
            query?: never;
            header?: never;
            path: {
                sid: number;
            };
            cookie?: never;
        };
        requestBody: {
            content: {
                "multipart/form-data": components["schemas"]["Body_put_map_api_sessions__sid__map_put"];
            };
        };
        responses: {
            /** @description Successful Response */
            200: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["LadarMapOut"];
                };
            };
            /** @description Validation Error */
            422: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["HTTPValidationError"];
                };
            };
        };
    };
    get_map_image_api_sessions__sid__map_image_get: {
        parameters: {
            query?: never;
            header?: never;
            path: {
                sid: number;
            };
            cookie?: never;
        };
        requestBody?: never;
        responses: {
            /** @description Successful Response */
            200: {
                headers: {
                    [name: string]: unknown;
                };
                content?: never;
            };
            /** @description Validation Error */
            422: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["HTTPValidationError"];
                };
            };
        };
    };
    get_parameters_api_sessions__sid__params_get: {
        parameters: {
            query?: never;
            header?: never;
            path: {
                sid: number;
            };
            cookie?: never;
        };
        requestBody?: never;
        responses: {
            /** @description Successful Response */
            200: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["ParametersOut"];
                };
            };
            /** @description Validation Error */
            422: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["HTTPValidationError"];
                };
            };
        };
    };
    patch_parameters_api_sessions__sid__params_patch: {
        parameters: {
            query?: never;
            header?: {
                /** @description Who makes the change (stored with it). */
                "x-operator"?: string | null;
            };
            path: {
                sid: number;
            };
            cookie?: never;
        };
        requestBody: {
            content: {
                "application/json": {
                    [key: string]: unknown;
                };
            };
        };
        responses: {
            /** @description Successful Response */
            200: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["ParametersOut"];
                };
            };
            /** @description Validation Error */
            422: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["HTTPValidationError"];
                };
            };
        };
    };
    list_robots_api_sessions__sid__robots_get: {
        parameters: {
            query?: never;
            header?: never;
            path: {
                sid: number;
            };
            cookie?: never;
        };
        requestBody?: never;
        responses: {
            /** @description Successful Response */
            200: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["RobotList"];
                };
            };
            /** @description Validation Error */
            422: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["HTTPValidationError"];
                };
            };
        };
    };
    register_robot_api_sessions__sid__robots__rid__put: {
        parameters: {
            query?: never;
            header?: never;
            path: {
                /** @description Robot id. */
                rid: string;
                sid: number;
            };
            cookie?: never;
        };
        requestBody: {
            content: {
                "application/json": components["schemas"]["RobotRegistration"];
            };
        };
        responses: {
            /** @description Successful Response */
            200: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["RobotOut"];
                };
            };
            /** @description Validation Error */
            422: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["HTTPValidationError"];
                };
            };
        };
    };
    add_observations_api_sessions__sid__robots__rid__observations_post: {
        parameters: {
            query?: never;
            header?: never;
            path: {
                /** @description Robot id. */
                rid: string;
                sid: number;
            };
            cookie?: never;
        };
        requestBody: {
            content: {
                "application/json": components["schemas"]["ObservationBatch"];
            };
        };
        responses: {
            /** @description Successful Response */
            200: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["BatchReceipt"];
                };
            };
            /** @description Validation Error */
            422: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["HTTPValidationError"];
                };
            };
        };
    };
    add_poses_api_sessions__sid__robots__rid__poses_post: {
        parameters: {
            query?: never;
            header?: never;
            path: {
                /** @description Robot id. */
                rid: string;
                sid: number;
            };
            cookie?: never;
        };
        requestBody: {
            content: {
                "application/json": components["schemas"]["PoseBatch"];
            };
        };
        responses: {
            /** @description Successful Response */
            200: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["BatchReceipt"];
                };
            };
            /** @description Validation Error */
            422: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["HTTPValidationError"];
                };
            };
        };
    };
    list_victims_api_sessions__sid__victims_get: {
        parameters: {
            query?: never;
            header?: never;
            path: {
                sid: number;
            };
            cookie?: never;
        };
        requestBody?: never;
        responses: {
            /** @description Successful Response */
            200: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["VictimList"];
                };
            };
            /** @description Validation Error */
            422: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["HTTPValidationError"];
                };
            };
        };
    };
    add_victim_api_sessions__sid__victims_post: {
        parameters: {
            query?: never;
            header?: {
                /** @description Who makes the change (stored with it). */
                "x-operator"?: string | null;
            };
            path: {
                sid: number;
            };
            cookie?: never;
        };
        requestBody: {
            content: {
                "application/json": components["schemas"]["VictimCreate"];
            };
        };
        responses: {
            /** @description Successful Response */
            201: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["Victim"];
                };
            };
            /** @description Validation Error */
            422: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["HTTPValidationError"];
                };
            };
        };
    };
    patch_victim_api_sessions__sid__victims__vid__patch: {
        parameters: {
            query?: never;
            header?: {
                /** @description Who makes the change (stored with it). */
                "x-operator"?: string | null;
            };
            path: {
                vid: number;
                sid: number;
            };
            cookie?: never;
        };
        requestBody: {
            content: {
                "application/json": components["schemas"]["VictimPatch"];
            };
        };
        responses: {
            /** @description Successful Response */
            200: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["Victim"];
                };
            };
            /** @description Validation Error */
            422: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["HTTPValidationError"];
                };
            };
        };
    };
    confirm_api_sessions__sid__victims__vid__confirm_post: {
        parameters: {
            query?: never;
            header?: {
                /** @description Who makes the change (stored with it). */
                "x-operator"?: string | null;
            };
            path: {
                vid: number;
                sid: number;
            };
            cookie?: never;
        };
        requestBody?: never;
        responses: {
            /** @description Successful Response */
            200: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["Victim"];
                };
            };
            /** @description Validation Error */
            422: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["HTTPValidationError"];
                };
            };
        };
    };
    reject_api_sessions__sid__victims__vid__reject_post: {
        parameters: {
            query?: never;
            header?: {
                /** @description Who makes the change (stored with it). */
                "x-operator"?: string | null;
            };
            path: {
                vid: number;
                sid: number;
            };
            cookie?: never;
        };
        requestBody?: never;
        responses: {
            /** @description Successful Response */
            200: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["Victim"];
                };
            };
            /** @description Validation Error */
            422: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["HTTPValidationError"];
                };
            };
        };
    };
    undo_api_sessions__sid__victims__vid__undo_post: {
        parameters: {
            query?: never;
            header?: {
                /** @description Who makes the change (stored with it). */
                "x-operator"?: string | null;
            };
            path: {
                vid: number;
                sid: number;
            };
            cookie?: never;
        };
        requestBody?: never;
        responses: {
            /** @description Successful Response */
            200: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["Victim"];
                };
            };
            /** @description Validation Error */
            422: {
                headers: {
                    [name: string]: unknown;
                };
                content: {
                    "application/json": components["schemas"]["HTTPValidationError"];
                };
            };
        };
    };
}
