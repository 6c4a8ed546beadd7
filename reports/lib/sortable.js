// Click a header cell to sort its table by that column (again to reverse);
// numbers sort as numbers, text as text.
document.querySelectorAll("table").forEach((table) => {
  const rows = Array.from(table.querySelectorAll("tr"));
  if (rows.length < 3) return;
  const header = rows[0];
  header.querySelectorAll("th, td").forEach((cell, column) => {
    cell.title = "sort by this column";
    cell.addEventListener("click", () => {
      const body = rows.slice(1);
      const key = (row) => (row.children[column] || {}).textContent || "";
      const up = cell.dataset.sorted !== "up";
      body.sort((a, b) => {
        const x = parseFloat(key(a)), y = parseFloat(key(b));
        const order = !isNaN(x) && !isNaN(y) ? x - y : key(a).localeCompare(key(b));
        return up ? order : -order;
      });
      cell.dataset.sorted = up ? "up" : "down";
      body.forEach((row) => row.parentNode.appendChild(row));
    });
  });
});
// For the browser test: how many images have not rendered.
window.addEventListener("load", () => {
  const broken = Array.from(document.images).filter((i) => !(i.complete && i.naturalWidth > 0));
  document.body.dataset.images = String(document.images.length);
  document.body.dataset.brokenImages = String(broken.length);
});
