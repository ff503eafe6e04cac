// The camnav start page: shows the building served by this camnavd, its floor plans and named
// destinations. The navigation client replaces this page as it grows.
"use strict";

async function main() {
  const status = document.getElementById("status");
  try {
    const res = await fetch("/api/v1/building");
    if (!res.ok) throw new Error("the server answered " + res.status);
    const building = await res.json();
    document.getElementById("title").textContent = building.name;
    document.title = building.name + " · camnav";
    status.textContent = building.floors.length + " floor(s), " + building.cameras.length +
      " camera(s), " + building.pois.length + " point(s) of interest.";
    const floors = document.getElementById("floors");
    for (const floor of building.floors) {
      const h = document.createElement("h2");
      h.textContent = floor.name;
      floors.appendChild(h);
      if (floor.image) {
        const img = document.createElement("img");
        img.src = "/api/v1/floors/" + encodeURIComponent(floor.id) + "/image";
        img.alt = "Floor plan of " + floor.name;
        floors.appendChild(img);
      }
    }
    const list = document.getElementById("destinations");
    for (const lm of building.landmarks.filter((l) => l.name)) {
      const li = document.createElement("li");
      li.textContent = lm.name;
      list.appendChild(li);
    }
  } catch (err) {
    status.textContent = "Could not load the building: " + err.message;
  }
}

main();
