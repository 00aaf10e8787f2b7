# The Earshot station image: the operator console (built with Node), the backend package and
# its locked dependencies. The station serves the console at / (EARSHOT_CONSOLE_DIR).
FROM node:22-slim AS console
WORKDIR /app/frontend
COPY frontend/ ./
RUN npm ci && npm run build

FROM python:3.11-slim
ENV UV_PYTHON_DOWNLOADS=never UV_PROJECT_ENVIRONMENT=/opt/earshot PATH=/opt/earshot/bin:$PATH \
    UV_COMPILE_BYTECODE=1 \
    EARSHOT_CONSOLE_DIR=/app/frontend/dist
# PortAudio, for `earshot listen` on a robot (`docker run --device /dev/snd ...`).
RUN apt-get update && apt-get install -y --no-install-recommends libportaudio2 \
    && rm -rf /var/lib/apt/lists/*
RUN pip install --no-cache-dir uv
WORKDIR /app/backend
COPY backend/pyproject.toml backend/uv.lock ./
RUN uv sync --frozen --no-dev --no-install-project
COPY backend/src ./src
COPY shared-schema /app/shared-schema
COPY --from=console /app/frontend/dist /app/frontend/dist
RUN uv sync --frozen --no-dev
ENTRYPOINT ["earshot"]
