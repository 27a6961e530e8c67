"""Reactive link maintenance (Sec. 3.2, Algorithm 4): radio models, the controller, missions."""
