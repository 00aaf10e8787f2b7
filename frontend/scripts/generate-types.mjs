// TypeScript types of the station's contracts, generated from ../shared-schema/ with
// openapi-typescript: `api.ts` from openapi.json, `messages.ts` from the JSON Schema of the
// stream's messages (its $defs wrapped as an OpenAPI 3.1 document's components, so both
// come out of one generator with the same rules for tuples and unions).
// `node scripts/generate-types.mjs` writes src/generated/; `--check` fails when they are stale.
import { readFile, writeFile } from 'node:fs/promises';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';
import openapiTS, { astToString } from 'openapi-typescript';

const here = dirname(fileURLToPath(import.meta.url));
const schemaDir = join(here, '..', '..', 'shared-schema');
const outDir = join(here, '..', 'src', 'generated');
const banner = '/* Generated from shared-schema/ by scripts/generate-types.mjs: do not edit. */\n\n';

async function readSchema(name) {
  return JSON.parse(await readFile(join(schemaDir, name), 'utf8'));
}

/** A JSON Schema with $defs as an OpenAPI document whose components are those definitions. */
function asComponents(schema, rootName) {
  const { $defs = {}, ...root } = schema;
  for (const key of ['$schema', '$id', 'title']) delete root[key];
  const text = JSON.stringify({ ...$defs, [rootName]: root }).replaceAll(
    '"#/$defs/',
    '"#/components/schemas/',
  );
  return {
    openapi: '3.1.0',
    info: { title: schema.title, version: '1' },
    paths: {},
    components: { schemas: JSON.parse(text) },
  };
}

async function generated() {
  const messages = asComponents(await readSchema('station-messages.schema.json'), 'StationMessage');
  return {
    'api.ts': banner + astToString(await openapiTS(await readSchema('openapi.json'))),
    'messages.ts': banner + astToString(await openapiTS(messages, { rootTypes: true })),
  };
}

const check = process.argv.includes('--check');
const stale = [];
for (const [name, text] of Object.entries(await generated())) {
  const path = join(outDir, name);
  if (check) {
    const current = await readFile(path, 'utf8').catch(() => null);
    if (current !== text) stale.push(name);
  } else {
    await writeFile(path, text);
    console.log(`wrote ${path}`);
  }
}
if (stale.length > 0) {
  console.error(
    `stale generated types in src/generated/: ${stale.join(', ')}; run \`npm run types\` in frontend/`,
  );
  process.exit(1);
}
