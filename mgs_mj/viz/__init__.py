"""What people look at: off-screen video (OSMesa) and self-contained HTML reports."""
