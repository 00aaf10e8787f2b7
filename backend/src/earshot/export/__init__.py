"""What the team hands in: victim export, RoboCup pois sheet, PDF sheet, map image."""
