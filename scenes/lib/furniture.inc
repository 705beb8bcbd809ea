/* Furniture for the example scenes: a table with a round top, made of
 * classes so that instances can be placed, scaled and recoloured. */
Include "leg.inc"

Class tabletop is
    dull smooth moderate brown cylinder at (0, 0, 0) scale (40, 600, 600) rotate (0, 0, 90)

Class table is
    (tabletop at (0, 700, 0) +
     (leg at (-400, 0, -400) + leg at (400, 0, -400))) +
    (leg at (-400, 0, 400) + leg at (400, 0, 400))
