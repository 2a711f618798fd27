"""Models computed in Python, below the inputs that use them: the bullet's exterior
ballistics and the linearised aim loop of the shooter's control. They take the input
objects as plain values (their types only for the type checker)."""
