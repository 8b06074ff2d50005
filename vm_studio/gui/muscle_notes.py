"""The "Notes" tab of the muscle editor: free-text comments of the database and of the selected muscle."""

from __future__ import annotations

from PySide6.QtCore import Signal
from PySide6.QtWidgets import QHBoxLayout, QLabel, QPlainTextEdit, QPushButton, QVBoxLayout, QWidget


class NotesPanel(QWidget):
    """Free-text comments of the database and of the selected muscle, applied with a button each."""

    database_comments_edited = Signal(str)
    muscle_comments_edited = Signal(str)

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.database_text = QPlainTextEdit()
        self.muscle_text = QPlainTextEdit()
        self.muscle_label = QLabel("Muscle comments")
        self.apply_database = QPushButton("Apply")
        self.apply_muscle = QPushButton("Apply")
        self.apply_database.clicked.connect(
            lambda: self.database_comments_edited.emit(self.database_text.toPlainText())
        )
        self.apply_muscle.clicked.connect(
            lambda: self.muscle_comments_edited.emit(self.muscle_text.toPlainText())
        )
        layout = QHBoxLayout(self)
        for label, text, button in (
            (QLabel("Database comments"), self.database_text, self.apply_database),
            (self.muscle_label, self.muscle_text, self.apply_muscle),
        ):
            column = QVBoxLayout()
            row = QHBoxLayout()
            row.addWidget(label, 1)
            row.addWidget(button)
            column.addLayout(row)
            column.addWidget(text, 1)
            layout.addLayout(column, 1)

    def show_texts(self, database: str | None, muscle_name: str | None, muscle: str | None) -> None:
        if database is not None and database != self.database_text.toPlainText():
            self.database_text.setPlainText(database)
        self.muscle_label.setText(f"Comments of {muscle_name}" if muscle_name else "Muscle comments")
        self.muscle_text.setEnabled(muscle is not None)
        self.apply_muscle.setEnabled(muscle is not None)
        if (muscle or "") != self.muscle_text.toPlainText():
            self.muscle_text.setPlainText(muscle or "")


__all__ = ["NotesPanel"]
