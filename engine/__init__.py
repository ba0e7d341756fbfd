"""gaitstudio's headless core: robot models, motions, simulation, the norm χ and the enhancer."""
