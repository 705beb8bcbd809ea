/* One table leg, 700 units tall, standing on the origin. */
Class leg is
    dark brown cylinder at (0, 0, 0) scale (700, 30, 30) rotate (0, 0, 90)
