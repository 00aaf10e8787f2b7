# The Earshot station image: the backend package and its locked dependencies.
FROM python:3.11-slim
ENV UV_PYTHON_DOWNLOADS=never UV_PROJECT_ENVIRONMENT=/opt/earshot PATH=/opt/earshot/bin:$PATH
RUN pip install --no-cache-dir uv
WORKDIR /app/backend
COPY backend/pyproject.toml backend/uv.lock ./
RUN uv sync --frozen --no-dev --no-install-project
COPY backend/src ./src
COPY shared-schema /app/shared-schema
RUN uv sync --frozen --no-dev
ENTRYPOINT ["earshot"]
