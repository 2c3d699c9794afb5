// Live updates. The server pushes every chaincode event of both chaincodes (server-sent events,
// resumed after a reconnect from the last event's checkpoint); on each, the page's #live part is
// fetched again and swapped in, so the page follows the ledger without a reload and a form
// outside #live keeps what was typed into it.
(function () {
  const status = document.getElementById('connection');
  let timer = null;
  let updates = 0;
  function refresh() {
    timer = null;
    fetch(location.href, { headers: { Accept: 'text/html' } })
      .then((response) => response.text())
      .then((text) => {
        const next = new DOMParser().parseFromString(text, 'text/html').getElementById('live');
        const live = document.getElementById('live');
        if (next && live) {
          live.innerHTML = next.innerHTML;
          updates += 1;
          document.body.dataset.updates = String(updates);
        }
      })
      .catch(() => {});
  }
  function soon() {
    if (timer === null) timer = setTimeout(refresh, 300);
  }
  const events = new EventSource('/events');
  events.onopen = () => {
    status.textContent = 'live';
    status.className = 'live';
  };
  // The server's streams are open: whatever happened since this page was read shows now.
  events.addEventListener('ready', soon);
  events.onerror = () => {
    status.textContent = 'reconnecting…';
    status.className = 'lost';
  };
  events.onmessage = soon;
})();
