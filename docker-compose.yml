# A team's deployment of Earshot: `docker compose up --build` runs the station with the
# demo mission's simulated robot (`earshot serve --tokens ...` for a real mission).
services:
  earshot:
    build:
      context: .
      dockerfile: backend/Dockerfile
    command: ["demo"]
    restart: "no"
