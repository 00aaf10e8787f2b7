# A team's deployment of Earshot: `docker compose up --build` runs the demo mission.
# The station service (REST, WebSocket, console) replaces this command when it lands.
services:
  earshot:
    build:
      context: .
      dockerfile: backend/Dockerfile
    command: ["demo"]
    restart: "no"
