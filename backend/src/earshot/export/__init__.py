"""What the team hands in: the victim export, and (later) sheets, map images and bundles."""
