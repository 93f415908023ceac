"use strict";
// Sortable leaderboard tables (softgrasp leaderboard render --html): click a column header, or
// press Enter on it, to sort the rows by that column; again to reverse. Cells carry their sort
// key in data-value; headers say data-type="number" or "text".

function sortTable(table, column) {
  const headers = Array.from(table.tHead.rows[0].cells);
  const header = headers[column];
  const ascending = header.getAttribute("aria-sort") !== "ascending";
  const numeric = header.dataset.type === "number";
  const key = (row) => {
    const value = row.cells[column].dataset.value;
    return numeric ? Number(value) : value;
  };
  const body = table.tBodies[0];
  const rows = Array.from(body.rows);
  rows.sort((a, b) => {
    const order = numeric ? key(a) - key(b) : key(a).localeCompare(key(b));
    return ascending ? order : -order;
  });
  for (const other of headers) {
    other.removeAttribute("aria-sort");
  }
  header.setAttribute("aria-sort", ascending ? "ascending" : "descending");
  body.append(...rows);
}

document.addEventListener("DOMContentLoaded", () => {
  for (const table of document.querySelectorAll("table.sortable")) {
    Array.from(table.tHead.rows[0].cells).forEach((header, column) => {
      header.tabIndex = 0;
      header.addEventListener("click", () => sortTable(table, column));
      header.addEventListener("keydown", (event) => {
        if (event.key === "Enter" || event.key === " ") {
          event.preventDefault();
          sortTable(table, column);
        }
      });
    });
  }
});
