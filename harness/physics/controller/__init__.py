"""ServoDyn-style controllers: the Bladed-style DLL interface (ROSCO), pitch handling, loose coupling."""
