"""What the team hands in: the victim export, the RoboCup pois sheet, the PDF sheet, the map image."""
